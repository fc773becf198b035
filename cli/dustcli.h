/*
 * dustcli.h -- libdustcli: what the command lines of dustdem (client/) and
 * dustdemd (daemon/) share: option tables and the one parser that reads
 * them (cli_opt_next, cli_opt_find, cli_opt_set), and numbers with
 * thousands separators (cli_thousands).  libc only: any room above core/
 * may use it (client/, daemon/, bench/); it uses nothing of the project.
 * Like every library it never prints or exits: the caller words the
 * message of each status, so every program keeps its own messages.
 */
#ifndef DUSTCLI_H
#define DUSTCLI_H

#include <stddef.h>
#include <stdint.h>

/* How an option's value is stored at `off` in the struct the table fills
 * (`size` is that member's size, checked). */
typedef enum cli_kind {
    CLI_FLAG,         /* bool, set to true; takes no value */
    CLI_STRING,       /* const char *: the argument itself (no copy) */
    CLI_CHARS,        /* char[size]: a copy of at most size - 1 bytes */
    CLI_INT,          /* int: a whole number in [min, max] */
    CLI_LONG,         /* long: a whole number in [min, max] */
    CLI_INT64,        /* int64_t: a whole number in [min, max] */
    CLI_DOUBLE,       /* double: a finite number in [min, max] */
    CLI_DOUBLE_WHOLE, /* double: a whole number in [min, max] */
    CLI_CUSTOM        /* the caller's own (its `tag` says which): cli_opt_set refuses it */
} cli_kind;

/* A row of an option table.  tag: the caller's own sub-kind (what its
 * messages call the value, or which custom parser reads it); the texts are
 * the caller's to print (NULL where it has none). */
typedef struct cli_opt {
    const char *name; /* as matched: "--threads", or "workers" where the caller strips "--" */
    cli_kind kind;
    int tag;
    double min, max;
    size_t off, size;
    const char *meta; /* the value's placeholder in usage lines ("N") */
    const char *env;  /* an environment variable that sets it */
    const char *dflt; /* the default, as text */
    const char *help;
} cli_opt;

/* Statuses of the parser. */
enum {
    CLI_OK = 0,
    CLI_E_UNKNOWN,  /* no row of that name */
    CLI_E_NO_VALUE, /* the option needs a value and none follows */
    CLI_E_VALUE,    /* a flag given a value (NAME=VALUE) */
    CLI_E_NUMBER,   /* not a number of its kind in [min, max] */
    CLI_E_LONG,     /* longer than its char array holds */
    CLI_E_KIND      /* CLI_CUSTOM, or the row's size does not fit its kind: the caller's (or the table's) to handle */
};

/* The row named by the first len bytes of name, or NULL. */
const cli_opt *cli_opt_find(const cli_opt *table, size_t n, const char *name, size_t len);

/* argv[*i], "NAME" or "NAME=VALUE": *o its row (also with the statuses
 * CLI_E_NO_VALUE and CLI_E_VALUE; NULL with CLI_E_UNKNOWN), *val its
 * value ("" for a flag; the next argument, *i advanced, when it has no
 * "="). */
int cli_opt_next(const cli_opt *table, size_t n, int argc, char **argv, int *i, const cli_opt **o, const char **val);

/* Stores val as row o says into the struct at base: CLI_OK, CLI_E_NUMBER,
 * CLI_E_LONG or CLI_E_KIND (nothing stored but for CLI_OK). */
int cli_opt_set(const cli_opt *o, void *base, const char *val);

/* v with thousands separators, "-12,510,000", into buf; returns buf. */
char *cli_thousands(char *buf, size_t cap, int64_t v);

#endif /* DUSTCLI_H */
