# Each suite needs its stages (and the tool's, the tool); a reduced profile
# runs the suites of what it holds.
# The CI's own check (tools/ci_selftest.sh): a test in every profile that
# passes, and fails when GF_CI_CANARY=1, so that a CI script that swallows a
# failing test shows up.
test('canary', find_program('bash'), args: ['-c', 'test "${GF_CI_CANARY:-0}" != 1'], suite: 'canary')
test_inc = include_directories('../src')
golden = '-DGF_TEST_GOLDEN_HASH=0x4a48b21907fdcb80ull'
# the kernel variants' goldens (test_determinism_variants)
golden_variants = '-DGF_TEST_GOLDEN_VARIANTS={0xafb99ff0bd08959dull,0xb82e85172a43c8ceull,0x32d147d30f6c0bb1ull}'
# GF_TEST_THREADS where the library runs teams on threads (builders.h's
# TEAM; test_dem asserts that gf_dem_step_threads agrees, and skips the
# tests of threads without them)
team_args = thread_dep.found() ? ['-DGF_TEST_THREADS'] : []
test_args = simd_args + [golden, golden_variants] + team_args
if have['particles'] and not have['friction']
  # the frictionless cases only: the others need friction
  test('dem_frictionless', executable('test_dem', 'test_dem.c', dependencies: [granflow_dep, check_dep, m_dep],
       include_directories: test_inc, c_args: test_args), env: ['CK_RUN_CASE=frictionless'], suite: 'dem', timeout: 600)
  # the frictionless kernel variants give the bits of the full build
  test('dem_variants', executable('test_dem_variants', 'test_dem.c', dependencies: [granflow_dep, check_dep, m_dep],
       include_directories: test_inc, c_args: test_args), env: ['CK_RUN_CASE=variants'], suite: 'dem', timeout: 600)
endif
if have['particles'] and have['friction']
test('dem', executable('test_dem', 'test_dem.c', dependencies: [granflow_dep, check_dep, m_dep],
     include_directories: test_inc, c_args: test_args), suite: 'dem', timeout: 600)
# every other SIMD level this machine runs must reproduce the same golden
# hash, i.e. the same bits as the build's own level
foreach level, vdep : simd_variants
  test('dem_determinism_' + level,
       executable('test_dem_' + level, 'test_dem.c', dependencies: [vdep, check_dep, m_dep],
                  include_directories: test_inc, c_args: simd_variant_args[level] + [golden, golden_variants] + team_args),
       env: ['CK_RUN_CASE=determinism'], suite: 'simd', timeout: 600)
endforeach
# stiff contacts, the time-step limit, Gamma = 20, a full lid, a tall column,
# diameters 1:5 (each test says what it asserts)
test('extreme', executable('test_extreme', 'test_extreme.c', dependencies: [granflow_dep, check_dep, m_dep],
     include_directories: test_inc, c_args: simd_args), suite: 'dem', timeout: 300)
endif
if have_tools
test('scene', executable('test_scene', 'test_scene.c', dependencies: [tools_dep, check_dep]), suite: 'scene')
# the pictures' raster: font, text, ticks, axes, colour bar, legend read back pixel by pixel
test('raster', executable('test_raster', 'test_raster.c', dependencies: [tools_dep, check_dep, m_dep]), suite: 'outputs')
test('cli_bad_input', find_program('bash'), args: [files('cli_bad_input.sh'), granflow_exe, meson.current_build_dir() / 'cli_tmp'], suite: 'scene',
     depends: is_variable('host_exe') ? [host_exe] : [], timeout: 180)
# every command and option the docs name is one granflow's --help lists
python3_docs = find_program('python3', required: false)
if python3_docs.found()
  test('docs', python3_docs, args: [files('readme_check.py'), granflow_exe, files('../README.md', '../tools/README.md',
       '../bench/README.md', '../include/README.md', '../tests/README.md')], suite: 'scene')
endif
# output paths checked before any step; SIGINT and SIGTERM stop a run cleanly
test('cli_outputs', find_program('bash'), args: [files('cli_outputs.sh'), granflow_exe, meson.current_build_dir() / 'cli_outputs_tmp'],
     suite: 'scene', timeout: 180)
# granflow envelope end to end on a tiny scene, envelope-query and granflow-host
test('envelope', find_program('bash'), args: [files('envelope_e2e.sh'), granflow_exe, host_exe,
     meson.current_build_dir() / 'envelope_tmp'], suite: 'online', timeout: 120)
endif
if have['fields']
test('fields', executable('test_fields', 'test_fields.c', dependencies: [granflow_dep, check_dep, m_dep],
     c_args: simd_args), suite: 'fields', timeout: 600)
test('convection', executable('test_convection', 'test_convection.c', dependencies: [granflow_dep, check_dep, m_dep],
     c_args: simd_args), suite: 'fields', timeout: 900)
endif
python3 = find_program('python3', required: false)
if python3.found() and have_tools
  test('outputs', python3, args: [files('check_outputs.py'), granflow_exe, meson.current_build_dir() / 'outputs_tmp'],
       suite: 'fields')
endif
# granflow report --quick: the page, its figures and the CSV (what CI runs)
if python3.found() and have_tools
  test('report', python3, args: [files('check_report.py'), granflow_exe, meson.current_build_dir() / 'report_tmp'],
       suite: 'report', timeout: 600)
  # granflow regress: the quick manifest over the reference scenes against its
  # committed baseline, and the command itself (a changed baseline, bands,
  # --update, JUnit structure, bad manifests)
  test('regress_quick', python3, args: [files('regress_check.py'), granflow_exe, meson.current_build_dir() / 'regress_tmp', 'quick'],
       suite: 'regress', timeout: 300)
  # --trajectory (extended XYZ, VTK) and --snapshot-png read back independently
  test('particle_output', python3, args: [files('particle_output_check.py'), granflow_exe, meson.current_build_dir() / 'particle_output_tmp'],
       suite: 'scene', timeout: 120)
  test('regress_self', python3, args: [files('regress_check.py'), granflow_exe, meson.current_build_dir() / 'regress_self_tmp', 'self'],
       suite: 'regress', timeout: 120)
endif
if have['fit']
test('fit', executable('test_fit', 'test_fit.c', dependencies: [granflow_dep, check_dep, m_dep]),
     suite: 'fit', timeout: 60)
endif
if have_tools
test('calibrate', executable('test_calibrate', 'test_calibrate.c', dependencies: [tools_dep, check_dep, m_dep]),
     suite: 'hydro')
endif
if have['hydro']
test('hydro', executable('test_hydro', 'test_hydro.c', dependencies: [granflow_dep, check_dep, m_dep],
     include_directories: include_directories('../tools/cli', '../tools/formats', '../tools/drivers')),
     suite: 'hydro', timeout: 600)
endif
if have['fit'] and have['hydro']
test('compaction', executable('test_compaction', 'test_compaction.c', dependencies: [granflow_dep, check_dep, m_dep]),
     suite: 'fit', timeout: 60)
endif
if have['mix'] and have['noise']
mix_golden = '-DGF_TEST_MIX_GOLDEN=0x01e3e33eef88d605ull'
test('mix', executable('test_mix', 'test_mix.c', dependencies: [granflow_dep, check_dep, m_dep],
     c_args: [mix_golden]), suite: 'mix', timeout: 300)
foreach level, vdep : simd_variants
  test('mix_determinism_' + level,
       executable('test_mix_' + level, 'test_mix.c', dependencies: [vdep, check_dep, m_dep], c_args: [mix_golden]),
       env: ['CK_RUN_CASE=determinism'], suite: 'simd', timeout: 120)
endforeach
endif

if have['online']
test('online', executable('test_online', 'test_online.c', dependencies: [granflow_dep, check_dep, m_dep]),
     suite: 'online', timeout: 300)
endif

# The library calls no allocator, stdio, file or clock function: statically
# on the archives (their undefined symbols) ...
if get_option('b_sanitize') == 'none' and not get_option('b_coverage')
  test('symbols', find_program('bash'),
       args: [files('check_symbols.sh')] + (thread_dep.found() ? ['--threads'] : []) +
             [libgranflow] + simd_variant_libs, suite: 'safety')
endif
# ... and at run time, every forbidden function wrapped (-Wl,--wrap) while
# the main entry points run
nolibc_wrapped = ['malloc', 'calloc', 'realloc', 'reallocarray', 'aligned_alloc', 'posix_memalign', 'memalign',
  'valloc', 'free', 'strdup', 'strndup', 'fopen', 'freopen', 'fdopen', 'tmpfile', 'fopen64', 'freopen64', 'tmpfile64', 'fclose', 'fflush', 'fread',
  'fwrite', 'fputs', 'puts', 'fputc', 'putchar', 'fgets', 'fgetc', 'getchar', 'perror', 'remove', 'rename',
  'printf', 'fprintf', 'snprintf', 'sprintf', 'vprintf', 'vfprintf', 'vsnprintf', 'vsprintf', 'fscanf', 'sscanf',
  'vfscanf', 'vsscanf', 'open', 'open64', 'close', 'read', 'write', 'time', 'clock', 'clock_gettime', 'gettimeofday',
  'abort', 'exit']
if have['particles']
if have['friction'] and have['lid']
test('checkpoint', executable('test_checkpoint', 'test_checkpoint.c', dependencies: [granflow_dep, check_dep, m_dep],
     c_args: team_args), suite: 'dem', timeout: 600)
endif
endif
if cc.has_link_argument('-Wl,--wrap=malloc') and have_all
  nolibc_link = []
  foreach f : nolibc_wrapped
    nolibc_link += '-Wl,--wrap=' + f
  endforeach
  test('nolibc', executable('test_nolibc', 'test_nolibc.c', dependencies: [granflow_dep, check_dep, m_dep],
       link_args: nolibc_link, c_args: team_args), suite: 'safety', timeout: 120)
endif
if have_tools
  subdir('fuzz')
endif
# a failed step, sample or advance leaves the state it began with
if have['particles'] and have['fields'] and have['hydro']
  test('naninf', executable('test_naninf', 'test_naninf.c', dependencies: [granflow_dep, check_dep, m_dep],
       include_directories: test_inc, c_args: simd_args + team_args), suite: 'safety', timeout: 300)
endif
# the build installed into a scratch DESTDIR: headers (config.h too), the
# static library, granflow.pc and the tools; then tools/examples/embed.c
# built against that tree with pkg-config alone (-std=c11 -pedantic -Werror)
# and run (issue 21). The example links the plain archive: not with
# sanitizers or coverage, whose runtimes the .pc does not name.
pkg_config_prog = find_program('pkg-config', 'pkgconf', required: false)
if pkg_config_prog.found() and not meson.is_cross_build() and get_option('b_sanitize') == 'none' and not get_option('b_coverage')
  # the programs this build makes (none when tools/ is left out, -Dtools=false)
  install_exes = []
  if is_variable('granflow_exe')
    install_exes += 'granflow'
  elif is_variable('plan_exe')
    install_exes += 'granflow-plan'
  endif
  if is_variable('host_exe')
    install_exes += 'granflow-host'
  endif
  test('install', find_program('bash'),
       args: [files('install_check.sh'), find_program('meson').full_path(), meson.project_build_root(),
              meson.current_build_dir() / 'install_tmp', meson.project_version(),
              get_option('prefix') / get_option('bindir'), files('../tools/examples/embed.c')] + install_exes,
       env: ['GF_CC=' + ' '.join(cc.cmd_array()), 'GF_PKG_CONFIG=' + pkg_config_prog.full_path()],
       suite: 'install', timeout: 120, is_parallel: false)
endif
# every command's --help, -h and help CMD, its options taken as the help lists them, --opt=VALUE
if have_tools
test('cli_help', find_program('bash'), args: [files('cli_help.sh'), granflow_exe, meson.current_build_dir() / 'cli_help_tmp'],
     suite: 'scene', depends: [host_exe], timeout: 180)
endif
# every public header alone (twice: its guard), as C11 and as C++11, -pedantic
# -Werror, against the build's config.h and every GF_HAVE_* 0 and 1 (issue 22);
# skipped (77) without a C++ compiler
gf_cxx_found = add_languages('cpp', required: false, native: false)
test('headers', find_program('bash'),
     args: [files('headers_check.sh'), meson.project_source_root() / 'include', meson.project_build_root() / 'include',
            meson.current_build_dir() / 'headers_tmp'],
     env: ['GF_CC=' + ' '.join(cc.cmd_array()),
           'GF_CXX=' + (gf_cxx_found ? ' '.join(meson.get_compiler('cpp').cmd_array()) : '')],
     suite: 'safety', timeout: 120)
