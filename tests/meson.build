test_inc = include_directories('../src')
test_args = simd_args + ['-DGF_TEST_GOLDEN_HASH=0xf69124b79a23cc24ull']
test('dem', executable('test_dem', 'test_dem.c', dependencies: [granflow_dep, check_dep, m_dep],
     include_directories: test_inc, c_args: test_args), suite: 'dem', timeout: 600)
test('scene', executable('test_scene', 'test_scene.c', dependencies: [tools_dep, check_dep]), suite: 'scene')
test('cli_bad_input', find_program('bash'), args: [files('cli_bad_input.sh'), granflow_exe, meson.current_build_dir() / 'cli_tmp'], suite: 'scene')
