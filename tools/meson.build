# The command-line tool, laid out by role:
#   cli/      the granflow program: main, the option parser, one cmd_*.c per command, the report's cases
#   formats/  the files it reads and writes: scene, particle, fields, checkpoint, dispersion, JSON, PNG, SVG
#   drivers/  the stages run for the commands: particles, model, mixer, realizations, calibration, diagnostics
#   examples/ programs an embedder reads: the whole chain, a minimal embed, a controller's host loop
# The scripts (run.sh, test.sh, setup.sh and the CI's checks) stay at the top of tools/.
tools_inc = include_directories('cli', 'formats', 'drivers')
stage_sizes_h = custom_target('stage_sizes.h', input: libgranflow, output: 'stage_sizes.h',
  command: [find_program('cli/stage_sizes.sh'), '@INPUT@', '@OUTPUT@'])
plan_src = ['cli/cmd_plan.c', stage_sizes_h, 'cli/args.c', 'formats/ini.c', 'formats/scene_io.c',
  'formats/fileutil.c'] + (have['hydro'] ? ['drivers/hydro_config.c'] : [])
if have_all
tools_lib = static_library('granflow_tools',
  'formats/ini.c', 'formats/scene_io.c', 'formats/particles_io.c', 'formats/fileutil.c', 'formats/png.c',
  'formats/raster.c', 'formats/fields_out.c', 'formats/fields_io.c', 'formats/checkpoint_io.c',
  'formats/dispersion_io.c', 'formats/svgplot.c', 'formats/particle_out.c', 'formats/flatjson.c',
  'drivers/fields_diag.c', 'drivers/solver_run.c', 'drivers/calibrate.c', 'drivers/fields_compare.c',
  'drivers/mix_run.c', 'drivers/particle_mix.c', 'drivers/realization.c', 'drivers/hydro_config.c',
  'drivers/hydro_run.c',
  'cli/args.c',
  include_directories: tools_inc, dependencies: granflow_dep)
tools_dep = declare_dependency(link_with: tools_lib, include_directories: tools_inc,
  dependencies: granflow_dep)
granflow_exe = executable('granflow', 'cli/granflow.c', 'cli/cmd_plan.c', stage_sizes_h, 'cli/cmd_run.c',
  'cli/cmd_ensemble.c', 'cli/cmd_calibrate.c', 'cli/cmd_hydro.c', 'cli/cmd_fit.c', 'cli/cmd_fit_column.c', 'cli/cmd_mix.c',
  'cli/cmd_envelope.c', 'cli/cmd_report.c', 'cli/report_cases.c', 'cli/cmd_regress.c',
  c_args: ['-DGF_SCENES_DIR="' + meson.project_source_root() / 'tools/scenes' + '"'],
  dependencies: [tools_dep, dependency('threads')], install: true)
else
# a reduced profile: the full tool needs every stage; the plan works in any
plan_exe = executable('granflow-plan', 'cli/plan_main.c', plan_src, include_directories: tools_inc,
  dependencies: [granflow_dep, m_dep], install: true)
endif
# the control loop of the integration example: the library's online stage and stdio only
if have['online']
  host_exe = executable('granflow-host', 'examples/host_loop.c', 'cli/args.c', 'formats/fileutil.c',
    include_directories: tools_inc, dependencies: [granflow_dep, m_dep], install: true)
endif
