# Fuzz targets of the scene and particle readers and of the binary blocks an
# embedder loads (envelope tables, DEM checkpoints). Every build runs the
# corpus (tests/fuzz/corpus/, see its README.md, and the reference scenes)
# through the targets as a regression test; with -Dfuzz=true (clang, see
# tools/fuzz.sh) the same targets are also linked with libFuzzer.
fuzz_targets = {
  'scene': [meson.current_source_dir() / 'corpus/scene', meson.project_source_root() / 'tools/scenes'],
  'particles': [meson.current_source_dir() / 'corpus/particles'],
  'envelope': [meson.current_source_dir() / 'corpus/envelope'],
  'checkpoint': [meson.current_source_dir() / 'corpus/checkpoint'],
}
if get_option('fuzz') and not cc.has_argument('-fsanitize=fuzzer')
  error('-Dfuzz=true needs a compiler that takes -fsanitize=fuzzer (clang with libFuzzer); ' +
        'tools/fuzz.sh sets up such a build with CC=clang')
endif
foreach name, corpus : fuzz_targets
  test('fuzz_corpus_' + name,
       executable('fuzz_' + name + '_corpus', 'fuzz_' + name + '.c', 'corpus_main.c', dependencies: tools_dep),
       args: corpus, suite: 'fuzz', timeout: 120)
  if get_option('fuzz')
    executable('fuzz_' + name, 'fuzz_' + name + '.c', dependencies: tools_dep, link_args: ['-fsanitize=fuzzer'])
  endif
endforeach
