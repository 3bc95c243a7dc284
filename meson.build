project('granflow', 'c',
  version: '0.1.0',
  license: 'MIT',
  meson_version: '>= 0.60',
  default_options: ['c_std=c11', 'warning_level=2', 'werror=true', 'buildtype=release', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')
add_project_arguments('-ffp-contract=off', '-fno-fast-math', '-D_POSIX_C_SOURCE=200809L', language: 'c')
m_dep = cc.find_library('m', required: false)

# SIMD level of the kernels
simd = get_option('simd')
if simd == 'auto'
  simd = 'none'
  if host_machine.cpu_family() == 'x86_64'
    if cc.run('#include <immintrin.h>\nint main(void){return __builtin_cpu_supports("avx512f") ? 0 : 1;}',
              name: 'build machine runs AVX-512').returncode() == 0
      simd = 'avx512'
    elif cc.run('int main(void){return __builtin_cpu_supports("avx2") ? 0 : 1;}',
                name: 'build machine runs AVX2').returncode() == 0
      simd = 'avx2'
    endif
  endif
endif
simd_args = []
if simd == 'avx2'
  simd_args = ['-mavx2', '-mno-fma', '-DGF_SIMD_AVX2']
elif simd == 'avx512'
  simd_args = ['-mavx512f', '-mavx2', '-mno-fma', '-DGF_SIMD_AVX512']
endif
message('granflow SIMD level: ' + simd)

inc = include_directories('include')

# Stages: the library holds what the options keep. fields samples the
# particles, so it needs them; the others stand alone.
have = {}
foreach st : ['particles', 'fields', 'hydro', 'fit', 'mix', 'online', 'friction', 'rotation', 'polydisperse', 'lid', 'noise']
  have += {st: get_option(st)}
endforeach
if have['fields'] and not have['particles']
  error('-Dfields=true needs -Dparticles=true (the fields sample the particle solver)')
endif
lib_src = files('src/core/status.c', 'src/core/rng.c', 'src/core/scene.c')
if have['particles']
  lib_src += files('src/dem/dem.c', 'src/dem/neighbor.c', 'src/dem/contact.c', 'src/dem/integrate.c',
                   'src/dem/step.c', 'src/dem/threads.c',
                   'src/dem/checkpoint.c')
endif
if have['fields']
  lib_src += files('src/fields/fields.c')
endif
if have['fit']
  lib_src += files('src/fit/lm.c', 'src/fit/roll.c', 'src/fit/compaction.c')
endif
if have['hydro']
  lib_src += files('src/hydro/config.c', 'src/hydro/ghosts.c', 'src/hydro/derived.c', 'src/hydro/limits.c',
                   'src/hydro/stress.c', 'src/hydro/step.c', 'src/hydro/mass.c', 'src/hydro/state.c',
                   'src/hydro/advance.c', 'src/hydro/view.c')
endif
if have['mix']
  lib_src += files('src/mix/plan.c', 'src/mix/build.c', 'src/mix/project.c', 'src/mix/interp.c',
                   'src/mix/advect.c', 'src/mix/seed.c', 'src/mix/indices.c', 'src/mix/ftle.c',
                   'src/mix/dispersion.c', 'src/mix/eddies.c', 'src/mix/restore.c', 'src/mix/confine.c')
endif
if have['online']
  lib_src += files('src/online/envelope.c')
  if have['hydro'] and have['mix']
    lib_src += files('src/online/refine.c')
  endif
endif
# the calibration (fields to the continuum model's laws) needs all three
if have['fields'] and have['fit'] and have['hydro']
  lib_src += files('src/calib/calib.c')
endif
conf = configuration_data()
foreach st, on : have
  conf.set10('GF_HAVE_' + st.to_upper(), on)
endforeach
subdir('include/granflow')
# every stage and feature: what the tools, most tests and bench/ need
have_all = true
foreach st, on : have
  have_all = have_all and on
endforeach
message('granflow profile: ' + (have_all ? 'every stage and feature' : 'a reduced one'))

lib_deps = [m_dep]
lib_args = simd_args
thread_dep = dependency('threads', required: get_option('threads'))
if thread_dep.found()
  lib_deps += thread_dep
  lib_args += ['-DGF_HAVE_PTHREADS']
endif

libgranflow = static_library('granflow', lib_src,
  include_directories: [inc, include_directories('src')],
  c_args: lib_args,
  dependencies: lib_deps,
  install: true)

granflow_dep = declare_dependency(link_with: libgranflow, include_directories: inc, dependencies: lib_deps)

# granflow.pc, for programs built against the installed library
# (#include <granflow/granflow.h>; cc app.c $(pkg-config --cflags --libs granflow))
pkg = import('pkgconfig')
pkg.generate(libgranflow,
  name: 'granflow',
  description: 'Vibrated granular media: particle solver, fields, continuum model, fits and mixing (no allocation, no I/O)')

# The library once more for every SIMD level this machine can run, so tests
# compare the levels bit for bit and bench/ times each one side by side.
simd_variant_args = {'none': []}
if host_machine.cpu_family() == 'x86_64'
  if cc.run('int main(void){return __builtin_cpu_supports("avx2") ? 0 : 1;}', name: 'runs AVX2').returncode() == 0
    simd_variant_args += {'avx2': ['-mavx2', '-mno-fma', '-DGF_SIMD_AVX2']}
  endif
  if cc.run('int main(void){return __builtin_cpu_supports("avx512f") ? 0 : 1;}', name: 'runs AVX-512').returncode() == 0
    simd_variant_args += {'avx512': ['-mavx512f', '-mavx2', '-mno-fma', '-DGF_SIMD_AVX512']}
  endif
endif
simd_variants = {}
simd_variant_libs = []
foreach level, vargs : simd_variant_args
  vlib = static_library('granflow_' + level, lib_src,
    include_directories: [inc, include_directories('src')],
    c_args: vargs + (thread_dep.found() ? ['-DGF_HAVE_PTHREADS'] : []),
    dependencies: lib_deps)
  simd_variant_libs += vlib
  simd_variants += {level: declare_dependency(link_with: vlib, include_directories: inc, dependencies: lib_deps)}
endforeach

have_tools = get_option('tools') and have_all
if get_option('tools') and not have_all
  message('the granflow tool needs every stage and feature: this profile builds granflow-plan alone')
endif
if get_option('tools') and host_machine.system() != 'none'
  subdir('tools')
endif
check_dep = dependency('check', required: get_option('tests'))
if check_dep.found()
  subdir('tests')
endif
# bench/ times host programs with the host's clock: not for cross builds
if not meson.is_cross_build() and have_all
  subdir('bench')
endif

# The library alone through a short reference scene, printing what every stage
# computed; tools/cross.sh runs it on other targets and compares the output.
# Not built for bare metal (system none), where only the library is built.
if host_machine.system() != 'none'
  selfcheck_exe = executable('granflow_selfcheck', 'tests/selfcheck.c', dependencies: granflow_dep)
  # the full profile's figures against the committed reference
  # (tests/selfcheck.ref, this program's output on x86-64; exact figures
  # bit for bit, the others within their tolerances); a reduced profile has
  # fewer stages and only runs it
  py_sc = find_program('python3', required: false)
  if have_all and py_sc.found() and not meson.is_cross_build()
    test('selfcheck', find_program('bash'), args: [files('tests/selfcheck_check.sh'), selfcheck_exe,
         files('tools/selfcheck_compare.py'), files('tests/selfcheck.ref'),
         meson.current_build_dir() / 'selfcheck.out'], suite: 'selfcheck', timeout: 300)
  else
    test('selfcheck', selfcheck_exe, suite: 'selfcheck', timeout: 300)
  endif
endif
