/*
 * granflow-plan: granflow plan alone, for the reduced profiles, where the
 * full tool (which needs every stage) is not built. Its options and --help
 * are those of granflow plan (tools/cli/cmd_plan.c).
 */
#include "commands.h"

int main(int argc, char **argv)
{
    return cmd_plan_alone(argc - 1, argv + 1);
}
