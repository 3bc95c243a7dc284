stage_sizes_h = custom_target('stage_sizes.h', input: libgranflow, output: 'stage_sizes.h',
  command: [find_program('stage_sizes.sh'), '@INPUT@', '@OUTPUT@'])
plan_src = ['cmd_plan.c', stage_sizes_h, 'args.c', 'ini.c', 'scene_io.c', 'fileutil.c'] + (have['hydro'] ? ['hydro_config.c'] : [])
if have_all
tools_lib = static_library('granflow_tools',
  'ini.c', 'scene_io.c', 'particles_io.c', 'fileutil.c', 'png.c', 'raster.c', 'fields_out.c', 'fields_io.c', 'fields_diag.c', 'solver_run.c', 'checkpoint_io.c', 'calibrate.c', 'fields_compare.c', 'args.c', 'mix_run.c', 'dispersion_io.c', 'particle_mix.c', 'realization.c',
  'hydro_config.c', 'hydro_run.c', 'svgplot.c', 'particle_out.c', 'flatjson.c',
  dependencies: granflow_dep)
tools_dep = declare_dependency(link_with: tools_lib, include_directories: include_directories('.'),
  dependencies: granflow_dep)
granflow_exe = executable('granflow', 'granflow.c', 'cmd_plan.c', stage_sizes_h, 'cmd_run.c', 'cmd_ensemble.c', 'cmd_calibrate.c', 'cmd_hydro.c', 'cmd_fit.c', 'cmd_mix.c', 'cmd_envelope.c', 'cmd_report.c', 'report_cases.c', 'cmd_regress.c',
  c_args: ['-DGF_SCENES_DIR="' + meson.project_source_root() / 'scenes' + '"'],
  dependencies: [tools_dep, dependency('threads')], install: true)
else
# a reduced profile: the full tool needs every stage; the plan works in any
plan_exe = executable('granflow-plan', 'plan_main.c', plan_src, dependencies: [granflow_dep, m_dep], install: true)
endif
# the control loop of the integration example: the library's online stage and stdio only
if have['online']
  host_exe = executable('granflow-host', 'host_loop.c', 'args.c', 'fileutil.c', dependencies: [granflow_dep, m_dep], install: true)
endif
