/* Numbers from the command line, with the messages every command gives:
 * the command, the option, what was given and what is accepted. */
#ifndef GF_TOOLS_ARGS_H
#define GF_TOOLS_ARGS_H
/* An integer in [lo, hi]. 0, or -1 after printing the message. */
int int_arg(const char *cmd, const char *opt, const char *v, long lo, long hi, long *out);
/* A finite number in [lo, hi]. 0, or -1 after printing the message. */
int num_arg(const char *cmd, const char *opt, const char *v, double lo, double hi, double *out);
#endif
