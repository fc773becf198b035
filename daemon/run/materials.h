/*
 * materials.h -- `dustdemd materials`: the material presets (core/effects/material.c)
 * with their constants, sources and the derived constants of a monomer pair,
 * as Markdown tables.  docs/materials.md holds this output
 * (docs/generate.sh writes it; a test checks it is current), so the numbers
 * in the documentation are computed by the code, never copied by hand.
 */
#ifndef DAEMON_MATERIALS_H
#define DAEMON_MATERIALS_H

int materials_main(int argc, char **argv);

#endif /* DAEMON_MATERIALS_H */
