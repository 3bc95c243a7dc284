/* The command line of every command: one table of options per command
 * drives both its parser and its --help, so the two cannot drift apart;
 * and the numbers from it, with the messages every command gives: the
 * command, the option, what was given and what is accepted. */
#ifndef GF_TOOLS_ARGS_H
#define GF_TOOLS_ARGS_H
#include <stddef.h>
#include <stdio.h>

/* An integer in [lo, hi]. 0, or -1 after printing the message. */
int int_arg(const char *cmd, const char *opt, const char *v, long lo, long hi, long *out);
/* A finite number in [lo, hi]. 0, or -1 after printing the message. */
int num_arg(const char *cmd, const char *opt, const char *v, double lo, double hi, double *out);

/* What an option takes: nothing, a word, an integer or a finite number
 * (the parser checks the numbers against [lo, hi] itself). */
enum { GF_FLAG, GF_STR, GF_INT, GF_NUM };

/* One option of a command. A table is an array of these ended by an entry
 * whose name is NULL; a command may join several tables (the mixing options
 * are one table shared by mix, compare-mixers and envelope). */
typedef struct gf_opt {
    const char *name;      /* "--out", or a short name such as "-o" */
    int type;              /* GF_FLAG, GF_STR, GF_INT, GF_NUM */
    const char *metavar;   /* what the value is called in the help: "DIR" */
    const char *help;      /* what the option does */
    const char *def;       /* its default, as the help says it (NULL: none to say) */
    const char *accepted;  /* the values accepted (NULL for a number: the range lo .. hi) */
    double lo, hi;         /* GF_INT, GF_NUM: the range */
    int key;               /* handed to the command with the value; 0 is a positional word */
    const char *alias;     /* another spelling (NULL: none) */
    int writes;            /* GF_WRITES_FILE, GF_WRITES_DIR: a path the command will write, checked as
                              it is parsed (before any work): a file that can be made there, a folder
                              that is one or can be made; 0: not an output */
} gf_opt;

enum { GF_WRITES_FILE = 1, GF_WRITES_DIR = 2 };

/* A command: how it is called and its options. */
typedef struct gf_cmd {
    const char *prog;      /* "granflow" */
    const char *name;      /* "run", "fit onset"; NULL: the program alone (granflow-host) */
    const char *synopsis;  /* what follows the name in the usage line: "SCENE.ini [options]" */
    const char *about;     /* what the command does; lines separated by \n */
    const gf_opt *const *tables;   /* NULL-ended; NULL: no options */
    int numbers_positional;        /* 1: a word such as -1.5 is a positional argument, not an option */
} gf_cmd;

/* An option or a positional word as the parser hands it to the command. */
typedef struct gf_arg {
    const gf_cmd *cmd;
    const gf_opt *opt;     /* NULL: a positional word, in val */
    int key;               /* opt->key, 0 for a positional word */
    const char *name;      /* the option as given, without =VALUE */
    const char *val;       /* the value (NULL for a flag) or the word */
    long l;                /* GF_INT: the value */
    double d;              /* GF_INT, GF_NUM: the value */
} gf_arg;

/* The command's part: takes one option or word; 0, or -1 after a message. */
typedef int (*gf_arg_fn)(void *ctx, const gf_arg *a);

/* Walks argv in order: --opt VALUE, --opt=VALUE, -o VALUE, flags and
 * positional words (anywhere; every word after "--" is positional), handing
 * each to fn. --help or -h prints the help on stdout and stops. Returns 0
 * when every word was taken, 1 after the help (the command exits 0), -1
 * after a message on stderr (the command exits 2): an unknown option, a
 * value missing or out of range, a value given to a flag, or fn's refusal. */
int gf_parse(const gf_cmd *c, int argc, char **argv, gf_arg_fn fn, void *ctx);
/* The exit status of a command after gf_parse returned r != 0. */
#define GF_PARSE_EXIT(r) ((r) > 0 ? 0 : 2)

/* The help: the usage line, what the command does, one line per option
 * (what it does, its default, what it accepts). */
void gf_help(FILE *fp, const gf_cmd *c);
/* "granflow run", "granflow fit onset", "granflow-host" into buf. */
const char *gf_label(const gf_cmd *c, char *buf, size_t n);
/* The values an option accepts, as its table says them (or its range). */
const char *gf_accepted(const gf_opt *o, char *buf, size_t n);
/* Every option of the command, "--out DIR, --quiet, ...", into buf. */
const char *gf_option_list(const gf_cmd *c, char *buf, size_t n);
/* A command's single positional word (the scene, say) into *slot: 0, or -1
 * after "LABEL: a second NOUN 'WORD'; accepted: ACCEPTED" when it has one. */
int gf_arg_one(const gf_arg *a, const char **slot, const char *noun, const char *accepted);
/* A repeated option's value (--set) onto list[*n]: 0, or -1 after "LABEL:
 * more than MAX OPT options" when the list is full. */
int gf_arg_push(const gf_arg *a, char **list, int *n, int max);
/* "LABEL: OPT 'VALUE'; accepted: ..." for a value the command refuses
 * (the accepted part from the table). Returns -1. */
int gf_arg_bad(const gf_arg *a);
#endif
