/*
 * run.h -- `dustdemd run`: one scene in the foreground.
 *
 *   dustdemd run SCENE.json --out DIR [--threads N] [--quiet]
 *
 * Exit status (shared by every verb of dustdemd, see main.c):
 *   0  finished; DIR/result.json written
 *   1  system error (out of memory, cannot create DIR or write the result)
 *   2  usage error, or the scene was refused (nothing written)
 *   3  the simulation failed (e.g. a non-finite value); no result.json
 */
#ifndef DAEMON_RUN_H
#define DAEMON_RUN_H

enum {
    DUSTDEMD_EXIT_OK = 0,
    DUSTDEMD_EXIT_SYSTEM = 1,
    DUSTDEMD_EXIT_USAGE = 2,
    DUSTDEMD_EXIT_SIMULATION = 3
};

/* argv[0] is "run".  Returns the exit status above. */
int run_main(int argc, char **argv);

/* The usage text of `run` (for dustdemd --help). */
const char *run_usage(void);

#endif /* DAEMON_RUN_H */
