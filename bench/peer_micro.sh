#!/usr/bin/env bash
# One-contact cases run by granflow and by LAMMPS (lmp) from the same start:
# an oblique pair collision with spins, and three disks hitting the left wall,
# the right wall and a vertically driven floor. Prints each final state of
# both codes and the largest relative difference.
#   bench/peer_micro.sh [--granflow PATH]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
gf="$here/../build/tools/granflow"
[ "${1:-}" = "--granflow" ] && gf=$2
command -v lmp >/dev/null 2>&1 || { echo "peer_micro: lmp not installed (apt-get install lammps)"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
T=0.42            # 3000 steps of 1.4e-4; granflow runs it as one drive cycle
A=$(awk -v T=$T 'BEGIN{pi=atan2(0,-1); printf "%.17g", 2.0*(T/(2*pi))^2}')   # Gamma = 2

scene() { # name width height mode count
cat > "$tmp/$1.ini" <<EOS
[scene]
name = $1
dimension = 2
seed = 1
[particles]
count = $5
diameter_min = 0.5
diameter_max = 1.5
areal_density = 1.2732395447351628
placement = file
file = $1.csv
[contact]
model = hooke_history
kn = 1.0e5
gamma_n = 63.4
kt = 28571.428571428572
gamma_t = 31.7
mu = 0.5
[container]
width = $2
height = $3
[drive]
mode = $4
gamma = 2
period = $T
[gravity]
g = $6
[run]
dt = 1.4e-4
settle_time = 0
cycles = 1
frames_per_cycle = 1
[grid]
cell = 1
EOS
}
lmp_head() { # walls(0/1) gravity
cat <<EOS
units lj
dimension 2
atom_style sphere
atom_modify map array
boundary f f p
newton off
comm_modify vel yes
region box block 0 50 0 50 -0.5 0.5 units box
create_box 1 box
EOS
}
lmp_tail() { # walls
cat <<EOS
set group all density/disc \$(4.0/PI)
pair_style gran/hooke/history 1.0e5 NULL 63.4 NULL 0.5 1
pair_coeff * *
timestep 1.4e-4
neighbor 0.2 bin
neigh_modify delay 0 every 1 check yes
fix 1 all nve/sphere disc
fix 3 all enforce2d
EOS
if [ "$1" = 1 ]; then cat <<EOS
fix 2 all gravity 1.0 vector 0 -1 0
fix wx all wall/gran hooke/history 1.0e5 NULL 63.4 NULL 0.5 1 xplane 0 50
fix wf all wall/gran hooke/history 1.0e5 NULL 63.4 NULL 0.5 1 yplane 0 NULL wiggle y $A $T
EOS
fi
cat <<EOS
dump d all custom 3000 $tmp/lmp.dump id x y vx vy omegaz
dump_modify d format float %.9g sort id
thermo 100000
run 3000
EOS
}

compare() { # name
  tail -n +2 "$tmp/$1.out" > "$tmp/gf.txt"
  awk 'f{print} /ITEM: ATOMS/{f=1}' "$tmp/lmp.dump" | tail -n "$(wc -l < "$tmp/gf.txt")" | cut -d' ' -f2- | tr ' ' ',' > "$tmp/l.txt"
  echo "$1: granflow | lammps (x,y,vx,vy,w)"
  paste -d'|' "$tmp/gf.txt" "$tmp/l.txt"
  paste -d, "$tmp/gf.txt" "$tmp/l.txt" | awk -F, '{for(k=1;k<=5;k++){a=$k; b=$(k+6); d=a-b; if(d<0)d=-d; s=(b<0?-b:b); if(s<1)s=1; r=d/s; if(r>m)m=r}} END{printf "  largest relative difference %.2g\n", m}'
}

# oblique pair collision with spins, no gravity, no walls reached
scene pair 50 50 none 2 0
printf 'x,y,vx,vy,w,d\n20,20,1,0.3,2,1\n21.2,20.5,-0.5,-0.2,-1,1.2\n' > "$tmp/pair.csv"
"$gf" run "$tmp/pair.ini" --quiet --dump "$tmp/pair.out" >/dev/null
{ lmp_head; cat <<EOS
create_atoms 1 single 20.0 20.0 0.0 units box
create_atoms 1 single 21.2 20.5 0.0 units box
set atom 1 diameter 1.0
set atom 2 diameter 1.2
velocity all set 0 0 0
set atom 1 vx 1.0 vy 0.3
set atom 2 vx -0.5 vy -0.2
set atom 1 omega 0 0 2.0
set atom 2 omega 0 0 -1.0
EOS
lmp_tail 0; } > "$tmp/pair.in"
lmp -in "$tmp/pair.in" -log none -screen none
compare pair

# walls: left, right, driven floor, with gravity
scene wall 50 0 vertical 3 1
printf 'x,y,vx,vy,w,d\n0.6,20,-0.7,0.9,1.5,1\n49.45,25,0.8,-0.6,-0.5,1\n25,0.55,1,-0.5,3,1\n' > "$tmp/wall.csv"
"$gf" run "$tmp/wall.ini" --quiet --dump "$tmp/wall.out" >/dev/null
{ lmp_head; cat <<EOS
create_atoms 1 single 0.6 20.0 0.0 units box
create_atoms 1 single 49.45 25.0 0.0 units box
create_atoms 1 single 25.0 0.55 0.0 units box
set group all diameter 1.0
velocity all set 0 0 0
set atom 1 vx -0.7 vy 0.9
set atom 1 omega 0 0 1.5
set atom 2 vx 0.8 vy -0.6
set atom 2 omega 0 0 -0.5
set atom 3 vx 1.0 vy -0.5
set atom 3 omega 0 0 3.0
EOS
lmp_tail 1; } > "$tmp/wall.in"
lmp -in "$tmp/wall.in" -log none -screen none
compare wall
