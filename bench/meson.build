# Benchmarks: `meson test -C build --benchmark` (or `ninja -C build benchmark`).
# Never part of the test suite: timings on a shared machine are not pass/fail.
bench_scenes = [meson.project_source_root() / 'tools/scenes/vshake-2000.ini',
                meson.project_source_root() / 'tools/scenes/hshake-2000.ini']
if get_option('tools')
  foreach level, vdep : simd_variants
    exe = executable('bench_dem_' + level, 'bench_dem.c',
      dependencies: [vdep, tools_dep], include_directories: include_directories('../src', '../tools/cli', '../tools/formats', '../tools/drivers'),
      c_args: simd_variant_args[level] + ['-D_GNU_SOURCE'])
    benchmark('dem_' + level, exe, args: bench_scenes, timeout: 1200)
  endforeach
  # the kernels specialised to a scene against the general one, side by side
  benchmark('kernels', executable('bench_kernels', 'bench_kernels.c', dependencies: [granflow_dep, tools_dep],
    include_directories: include_directories('../tools/cli', '../tools/formats', '../tools/drivers'), c_args: ['-D_GNU_SOURCE']), args: [bench_scenes[0], '5'],
    timeout: 1200)
  benchmark('fields', executable('bench_fields', 'bench_fields.c', dependencies: [granflow_dep, tools_dep],
    include_directories: include_directories('../tools/cli', '../tools/formats', '../tools/drivers')), args: bench_scenes[0])
  py = find_program('python3', required: false)
  if py.found()
    benchmark('hydro_convergence', py, args: [files('hydro_convergence.py'), granflow_exe,
      meson.project_source_root() / 'tools/scenes/vshake-2000-hydro.ini', meson.current_build_dir() / 'hydro_convergence'],
      timeout: 3600)
  endif
  # the full accuracy-against-run-time report (granflow report; --quick is the test 'report')
  benchmark('report', granflow_exe, args: ['report', '--out', meson.current_build_dir() / 'report'], timeout: 1800)
  benchmark('peer_lammps_contacts', find_program('peer_micro.sh'), args: ['--granflow', granflow_exe])
  benchmark('peer_lammps', find_program('peer.sh'),
    args: ['--granflow', granflow_exe, '--repeats', '3'], timeout: 3600)
  benchmark('peer_lammps_2threads', find_program('peer.sh'),
    args: ['--granflow', granflow_exe, '--repeats', '3', '--threads', '2'], timeout: 3600)
endif
# the mixing stage on every SIMD level; bench/mix_levels.sh runs them interleaved
foreach level, vdep : simd_variants
  benchmark('mix_' + level, executable('bench_mix_' + level, 'bench_mix.c', dependencies: [vdep],
    c_args: ['-D_GNU_SOURCE']))
endforeach
# the online estimate: table queries and refinement ticks at several budgets
benchmark('online', executable('bench_online', 'bench_online.c', dependencies: [granflow_dep],
  c_args: ['-D_GNU_SOURCE']), timeout: 1800)
benchmark('online_coarse', executable('bench_online_c', 'bench_online.c', dependencies: [granflow_dep],
  c_args: ['-D_GNU_SOURCE']), args: ['25', '40', 'rkl2'], timeout: 1800)
benchmark('hydro', executable('bench_hydro', 'bench_hydro.c', dependencies: [granflow_dep],
  c_args: ['-D_GNU_SOURCE']))
