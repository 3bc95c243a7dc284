/*
 * granflow-plan: granflow plan alone, for the reduced profiles, where the
 * full tool (which needs every stage) is not built.
 */
#include <stdio.h>
#include <string.h>
#include "commands.h"

int main(int argc, char **argv)
{
    if (argc >= 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))) {
        printf("usage: granflow-plan SCENE.ini [--set section.key=value]... [--tracers N]\n"
               "  bytes every stage's buffer needs for the scene in this build, and the code size of every stage\n");
        return 0;
    }
    return cmd_plan(argc - 1, argv + 1);
}
