# granflow/config.h: the stages and features this build of the library holds
configure_file(output: 'config.h', configuration: conf, input: 'config.h.in')
