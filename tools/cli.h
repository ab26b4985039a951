/* cli.h - what every phx verb shares: option tables (parsing and help), camera options,
 * errors, inputs and JSON output. */
#ifndef PHX_CLI_H
#define PHX_CLI_H

#include <stdio.h>

#include "phx.h"
#include "phx_io.h"

/* Exit statuses: 0 success, 1 internal failure, 2 bad usage or bad input. */
enum { PHX_EXIT_OK = 0, PHX_EXIT_FAIL = 1, PHX_EXIT_USAGE = 2 };

/* Camera options as vtkCamera spells them; unset ones come from ResetCamera. */
typedef struct cli_camera {
  int has_position, has_focal, has_up, has_scale, has_angle;
  double position[3], focal[3], up[3];
  double parallel_scale, view_angle;
} cli_camera;

/* Prints "phx: message" on one line to stderr. Returns PHX_EXIT_USAGE. */
int cli_error(const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/*
 * One option of a verb. Each verb has ONE table of these: getopt_long parses argv with
 * it, and `phx VERB --help` is printed from it, so help and parser cannot disagree.
 *  - name: the long name without "--" (NULL only in the entry that ends the table);
 *  - key: a short option letter ('o' gives -o), or a value >= CLI_LONG for a long-only
 *    option; cli_next returns it;
 *  - arg: the value's placeholder in help ("N", "x,y,z"); NULL for a flag;
 *  - def: the default as help shows it; NULL for a flag (off unless given), or for an
 *    option whose absence the help text itself explains;
 *  - help: what the option does (help wraps it).
 */
enum { CLI_LONG = 256 };
typedef struct cli_opt {
  const char *name;
  int key;
  const char *arg, *def, *help;
} cli_opt;

/* A verb: what `phx --help` lists and `phx VERB --help` prints. summary: one line for the
 * list; about: the help's paragraph. camera: the verb takes the camera options
 * (cli_camera_opts). notes: printed after the options, or NULL. */
typedef struct cli_verb {
  const char *name, *synopsis, *summary, *about;
  const cli_opt *opts;
  int camera;
  const char *notes;
} cli_verb;

/* The camera options, one table shared by every verb with camera = 1. */
extern const cli_opt cli_camera_opts[];

/* What cli_next returns besides an option's key. */
enum {
  CLI_END = -1,       /* argv is used up */
  CLI_FAIL = -2,      /* an error line was printed: exit PHX_EXIT_USAGE */
  CLI_HELP = -3,      /* -h or --help: the verb's help is on stdout: exit PHX_EXIT_OK */
  CLI_POSITIONAL = 1, /* a non-option argument, in *value */
};

typedef struct cli_parser {
  const cli_verb *verb;
  cli_camera *cam;
  int argc;
  char **argv;
  void *longopts; /* struct option[], owned */
  char shortopts[64];
} cli_parser;

/*
 * Starts parsing a verb's arguments (argv[0] is the verb's name) with getopt_long:
 * --opt value, --opt=value, unambiguous prefixes of long names and the table's short
 * options, in any order with the positional arguments; -h and --help print the verb's
 * help. cam receives the camera options (NULL when the verb takes none). Returns 0, or
 * PHX_EXIT_FAIL after an error line when out of memory.
 */
int cli_parser_init(cli_parser *p, const cli_verb *verb, cli_camera *cam, int argc, char **argv);

/*
 * The next option's key (its value in *value, NULL for a flag), CLI_POSITIONAL, CLI_END,
 * CLI_HELP or CLI_FAIL. Camera options are applied to the parser's cam, not returned.
 * Unknown or ambiguous options, missing values and values given to flags print one line
 * naming the option and pointing to `phx VERB --help`.
 */
int cli_next(cli_parser *p, const char **value);
void cli_parser_free(cli_parser *p);

/* The verb's one INPUT from a CLI_POSITIONAL value: stores it in *input and returns -1,
 * or, when *input is already set, prints "VERB: more than one INPUT" and returns
 * PHX_EXIT_USAGE (the status the verbs' loops stop on). */
int cli_take_input(const cli_parser *p, const char **input, const char *value);

/* Prints a verb's help (usage, options with their defaults, notes) to out. */
void cli_verb_help(FILE *out, const cli_verb *verb);

/* The index of value in choices (a NULL-terminated list of words); -1 after printing
 * "--OPTION wants a, b or c, got 'x'". */
int cli_choice(const char *option, const char *value, const char *const *choices);

/*
 * --max-memory BYTES, the same on every verb that loads a grid (render, stats, sort,
 * export): each of their tables holds the entry
 *   {"max-memory", CLI_MAX_MEMORY, "BYTES", "half the RAM", CLI_MAX_MEMORY_HELP}
 * and cli_next applies it itself (it never returns the key): the budget holds for the
 * rest of the process, for cli_input_open and cli_gen_fits_memory. BYTES is a positive
 * integer with an optional suffix K, M or G (powers of 1024).
 */
enum { CLI_MAX_MEMORY = CLI_LONG + 950 };
#define CLI_MAX_MEMORY_HELP                                                                  \
  "refuse a grid whose loading would need more memory than BYTES (suffix K, M or G), "      \
  "before allocating it"

/* A built-in grid's arrays against the memory budget: 0, or prints "NAME: needs X for the
 * grid; the memory budget is Y (--max-memory)" and returns PHX_EXIT_USAGE. */
int cli_gen_fits_memory(const phx_gen_grid *g);

/* --threads N, the same for every verb: 1..CLI_MAX_THREADS. Returns N, or -1 after
 * printing the error. */
enum { CLI_MAX_THREADS = 1024 };
int cli_parse_threads(const char *value);

/*
 * The camera for the given bounds: vtkRenderer::ResetCamera's (looking down -z,
 * perspective, 30 degrees), with every option the user gave applied on top.
 * --parallel-scale selects a parallel projection, --view-angle a perspective one.
 */
void cli_camera_resolve(phx_camera_desc *out, const cli_camera *cam, const double bounds[6]);

/* cli_camera_resolve, then the view: returns 0, or prints why the camera is invalid and
 * returns PHX_EXIT_USAGE. */
int cli_view(phx_view *view, phx_camera_desc *out, const cli_camera *cam, const double bounds[6]);

/* The median of n values (sorted in place); 0 for n = 0. */
double cli_median(double *v, int n);

/* "a,b,..." with exactly n finite numbers and nothing else: 1, else 0. */
int cli_parse_numbers(double *out, int n, const char *s);

/* A decimal integer option value in [min, max]: returns it, or -1 after printing an
 * error naming the option and the range. */
long long cli_parse_count(const char *option, const char *value, long long min, long long max);

/* The usable CPU count (at least 1). */
int cli_cpu_count(void);

/*
 * A verb's INPUT: a grid file (read through VTK, see phx_io.h) or a built-in grid
 * ("gen:NAME?KEY=VALUE...", see phx_gen_parse), with the bounds of its finite points.
 * Built-in grids also carry their cell arrays kappa and emission.
 */
typedef struct cli_input {
  int is_gen;
  phx_grid grid;
  phx_gen_grid gen;
  const phx_block *blocks;
  size_t nblocks;
  double bounds[6];
} cli_input;

/* Opens INPUT (q: optional PLOT3D solution file). Returns 0, or prints a one-line error
 * naming the input and returns PHX_EXIT_USAGE. */
int cli_input_open(cli_input *in, const char *path, const char *q);
void cli_input_close(cli_input *in);

/*
 * JSON output, all through cJSON. cli_json_put adds item to obj under key, taking
 * ownership of it, and aborts (a programming error) when obj already has that key, so
 * no output repeats a key. The num, str and bool forms are shorthands for it.
 */
struct cJSON;
struct cJSON *cli_json_object(void); /* aborts when out of memory */
void cli_json_put(struct cJSON *obj, const char *key, struct cJSON *item);
void cli_json_num(struct cJSON *obj, const char *key, double v);
void cli_json_str(struct cJSON *obj, const char *key, const char *s);
void cli_json_bool(struct cJSON *obj, const char *key, int v);
/* The camera: position, focal_point, view_up, parallel, and parallel_scale or view_angle. */
struct cJSON *cli_json_camera(const phx_camera_desc *cam);
/* Prints root on stdout and deletes it. Returns 0, or PHX_EXIT_FAIL after an error line
 * when out of memory or stdout cannot be written. */
int cli_json_print(struct cJSON *root);

#endif
