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

lib_src = files(
  'src/core/status.c',
  'src/core/rng.c',
  'src/core/scene.c',
  'src/dem/dem.c',
  'src/dem/neighbor.c',
  'src/dem/contact.c',
  'src/dem/integrate.c',
  'src/dem/step.c',
  'src/dem/threads.c',
  'src/fields/fields.c',
  'src/fit/lm.c',
  'src/fit/roll.c',
  'src/fit/compaction.c',
  'src/hydro/hydro.c',
)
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

if get_option('tools')
  subdir('tools')
endif
check_dep = dependency('check', required: get_option('tests'))
if check_dep.found()
  subdir('tests')
endif
subdir('bench')
