# granflow/config.h: the stages and features this build of the library holds;
# installed next to the other public headers, which include it
configure_file(output: 'config.h', configuration: conf, input: 'config.h.in',
  install: true, install_dir: get_option('includedir') / 'granflow')
# every public header, whatever the profile: granflow.h includes those of the
# stages config.h says the build holds, and a left-out stage's header only
# declares what this build's library lacks
install_headers('granflow.h', 'core.h', 'scene.h', 'dem.h', 'fields.h', 'fit.h', 'compaction.h', 'hydro.h', 'mix.h',
  'envelope.h', 'refine.h', 'calib.h', subdir: 'granflow')
