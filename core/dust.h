/*
 * dust.h -- public API of libdustcore, the dust-aggregate DEM engine.
 *
 * The engine integrates translation and rotation of adhesive elastic spheres
 * ("monomers") that interact only through contacts, with the contact model of
 * Wada et al. (2007, ApJ 661, 320): JKR normal force with create/break
 * hysteresis, optional normal damping, and sliding, rolling and twisting
 * springs that turn inelastic past critical displacements.  The full model is
 * specified in docs/model.md; section numbers (§n) below refer to
 * it.
 *
 * Units: SI at every interface of this header (m, kg, s, N, J, rad).  The only
 * exception is the time step, given as h = dt / t_c (docs/model.md §10), because
 * that is how the literature states it; the resolved dt in seconds is reported.
 *
 * Layers, from low to high:
 *   dust_material / dust_effects  -- what a scene is made of and which effects run
 *   dust_system + dust_sim        -- particles, contacts, the time step
 *   dust_scene + dust_job         -- a whole run: set-up, stopping rule, result
 *
 * Conventions: every fallible function returns a dust_status and, where a
 * human needs detail, writes a NUL-terminated message into a caller buffer
 * (err, errlen; may be NULL/0).  The library never prints and never exits.
 * Objects are created with *_new and destroyed with *_destroy(&p), which sets
 * p to NULL.
 *
 * Determinism: for the same inputs and thread count every result is bitwise
 * reproducible, and the engine is written so that results are also bitwise
 * identical for any thread count (fixed-order gathers and block reductions,
 * see sim.c).
 */
#ifndef DUST_H
#define DUST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DUST_VERSION "0.1.0"

/* ------------------------------------------------------------------ errors */

typedef enum dust_status {
    DUST_OK = 0,
    DUST_EINVAL,      /* an input field is out of range or inconsistent */
    DUST_ENOMEM,      /* allocation failed */
    DUST_ENONFINITE,  /* a non-finite value appeared in the state */
    DUST_ECOINCIDENT, /* two particle centres (nearly) coincide */
    DUST_ESTABILITY,  /* time step beyond the stability limit */
    DUST_EOVERLAP,    /* initial configuration overlaps too much */
    DUST_EINTERNAL,   /* an internal invariant failed (a bug) */
    DUST_EUNSUPPORTED /* asked for something this build or machine cannot do (an engine) */
} dust_status;

/* A static, human-readable name for a status code. */
const char *dust_strerror(dust_status st);

/* ----------------------------------------------------------------- hashing */

/* 64-bit FNV-1a: folds len bytes of data into h; a hash starts from
 * DUST_FNV1A_BASIS.  The one copy behind dust_state_hash,
 * dust_particle_set_hash and the checkpoint's identities (hash.c). */
#define DUST_FNV1A_BASIS 0xcbf29ce484222325ull
uint64_t dust_fnv1a(uint64_t h, const void *data, size_t len);

/* ---------------------------------------------------------------- material */

/* One kind of monomer: its radius and material constants (docs/model.md §2). */
typedef struct dust_material {
    double radius;                        /* m */
    double density;                       /* kg m^-3 */
    double youngs_modulus;                /* Pa */
    double poisson_ratio;                 /* 1 */
    double surface_energy;                /* J m^-2 (gamma) */
    double critical_rolling_displacement; /* m (xi_crit) */
} dust_material;

/* The ice monomer of docs/model.md §2: r1 = 0.1 um, rho = 1000, E = 7 GPa,
 * nu = 0.25, gamma = 0.1 J/m^2, xi_crit = 0.8 nm. */
dust_material dust_material_ice(void);

/* Named material presets (material.c lists each one's constants and
 * source; docs/materials.md shows them with the derived pair constants).
 * Names are at most DUST_MATERIAL_NAME_MAX - 1 characters. */
#define DUST_MATERIAL_NAME_MAX 16
typedef struct dust_material_preset {
    const char *name;       /* "ice", "silicate", ... */
    dust_material material;
    const char *source;     /* where the constants come from */
} dust_material_preset;

/* The i-th preset (0, 1, ...), or NULL past the end. */
const dust_material_preset *dust_material_preset_at(int i);

/* The preset of that name, or NULL. */
const dust_material_preset *dust_material_preset_find(const char *name);

/* Whether m equals the preset's constants bit for bit. */
bool dust_material_is_preset(const dust_material *m, const dust_material_preset *p);

/* The constants of m in one fixed order: radius, density, youngs_modulus,
 * poisson_ratio, surface_energy, critical_rolling_displacement.  The one
 * list by which materials are compared and hashed. */
#define DUST_MATERIAL_FIELDS 6
void dust_material_values(const dust_material *m, double v[DUST_MATERIAL_FIELDS]);

/* Whether a and b are the same material, constant for constant (bit for bit). */
bool dust_material_same(const dust_material *a, const dust_material *b);

/* Checks every field; names the bad one in err (prefix: field path). */
dust_status dust_material_check(const dust_material *m, const char *path, char *err, size_t errlen);

/* Derived constants of one species pair (docs/model.md §2).  Mixing rules for
 * unlike materials: E*, G*, G_tw and s_crit as in §2; gamma_ij =
 * sqrt(gamma_i gamma_j) (Berthelot; a project decision, docs/model.md is silent);
 * xi_crit,ij = (xi_i + xi_j)/2 (project decision). */
typedef struct dust_pair_constants {
    double ri, rj;        /* radii, m */
    double mi, mj;        /* masses, kg */
    double R, mu;         /* reduced radius (m) and mass (kg) */
    double estar, gstar, gtw; /* Pa */
    double gamma;         /* J m^-2 */
    double a0, delta0, deltac; /* m */
    double fc;            /* pull-off force 3 pi gamma R, N */
    double kn, ks, kr, kt; /* N/m, N/m, N/m, N m/rad */
    double s_crit, xi_crit, phit_crit; /* m, m, rad */
    double nu_i, nu_j;    /* Poisson ratios */
    double un_break;      /* U_N(-delta_c), J */
} dust_pair_constants;

void dust_pair_constants_compute(const dust_material *a, const dust_material *b, dust_pair_constants *pc);

/* t_c = sqrt(m delta_c / F_c) for two equal spheres of material m (§10), s. */
double dust_time_unit(const dust_material *m);

/* The energy an undamped contact loses in one touch-to-break cycle,
 * U_N(-delta_c) - U_N(0) = 0.935503 F_c delta_c (docs/model.md §3), J, and the
 * sticking velocity of a head-on pair that follows from it: the pair sticks
 * when its relative kinetic energy mu v^2 / 2 is at most that loss, so
 * v_s = sqrt(2 * 0.935503 F_c delta_c / mu), m/s (equal spheres, mu = m/2:
 * sqrt(4 * 0.935503 F_c delta_c / m), model.md §13.3). */
double dust_touch_break_loss(const dust_material *a, const dust_material *b);
double dust_sticking_velocity(const dust_material *a, const dust_material *b);

/* ----------------------------------------------------------------- effects */

/* Effect kinds.  Each kind has a registry of named effects (effects/registry.c)
 * with a "none" entry; a scene chooses one per kind.  An effect that is off is
 * not computed and gets no storage. */
typedef enum dust_effect_kind {
    DUST_KIND_NORMAL = 0,
    DUST_KIND_DAMPING,
    DUST_KIND_SLIDING,
    DUST_KIND_ROLLING,
    DUST_KIND_TWISTING,
    DUST_KIND_COUNT
} dust_effect_kind;

#define DUST_EFFECT_NAME_MAX 24

typedef struct dust_effects {
    char name[DUST_KIND_COUNT][DUST_EFFECT_NAME_MAX]; /* e.g. "jkr","none","wada","wada","wada" */
    double damping_ratio;  /* zeta, for damping "viscous"; 1 */
    double t_vis;          /* T_vis, for damping "viscoelastic"; s */
} dust_effects;

/* The full Wada model, no damping. */
dust_effects dust_effects_default(void);

/* Name of a kind ("normal", "damping", ...). */
const char *dust_effect_kind_name(dust_effect_kind k);

/* i-th registered effect name of a kind, or NULL past the end. */
const char *dust_effect_registered(dust_effect_kind k, int i);

/* Checks names and coefficients against the registry and each other. */
dust_status dust_effects_check(const dust_effects *e, char *err, size_t errlen);

/* -------------------------------------------------------------- the system */

#define DUST_MAX_MATERIALS 8

/* A particle configuration with its initial contacts, ready to simulate.
 * Arrays are owned by the system (dust_system_alloc/free).  Positions x,
 * velocities v and spins w hold 3 doubles per particle (x0,y0,z0,x1,...). */
typedef struct dust_system {
    size_t n;                 /* particles */
    double *x, *v, *w;        /* m, m/s, rad/s; 3n each */
    uint8_t *material;        /* index into materials[], n entries */
    int n_materials;
    dust_material materials[DUST_MAX_MATERIALS];
    size_t n_contacts;        /* initial contacts */
    int32_t *contacts;        /* 2 per contact, (i, j) with i < j; pointers
                                 start along the bond, phi_t = 0 (§4, §14) */
    /* Bookkeeping for collisions (0 when not a collision). */
    size_t n_target, n_projectile; /* particles [0, n_target) are the target */
} dust_system;

dust_status dust_system_alloc(dust_system *s, size_t n, size_t n_contacts);
void dust_system_free(dust_system *s);

/* ------------------------------------------------------------- simulation */

typedef struct dust_sim dust_sim;

/* How a contact created inside a step is treated (docs/model.md §10-11).
 * BOUNDARY: detected at the step boundary and acting from there on (§11, the
 * reference scheme); its first impulse misses the part of the step the pair
 * already overlapped, a first-order error in dt.  SUBSTEP: the touching time
 * inside the step is estimated from the approach rate, t* = t - delta/u, and
 * the first impulse gets the missing (or surplus) part F_N (t - t* - dt/2). */
typedef enum dust_creation { DUST_CREATION_BOUNDARY = 0, DUST_CREATION_SUBSTEP = 1 } dust_creation;

/* Engines that run the time step (physics is the same: docs/gpu.md).
 * CPU: the reference engine (sim.c), its own thread team.  CUDA: the device
 * engine (core/engine/gpu/) on an NVIDIA GPU, in builds configured with
 * DUST_CUDA.  GPU_HOST: the device engine's algorithms executed serially
 * on the host -- slow; for tests and debugging of the device code, and
 * bitwise identical to CPU in its trajectory. */
typedef enum dust_engine { DUST_ENGINE_CPU = 0, DUST_ENGINE_CUDA = 1, DUST_ENGINE_GPU_HOST = 2 } dust_engine;

/* "cpu", "cuda", "gpu-host"; NULL for an unknown value. */
const char *dust_engine_name(dust_engine e);
/* The engine of a name, or -1. */
int dust_engine_parse(const char *name);
/* 1 if the engine can run in this build on this machine; else 0 with the
 * reason in err (e.g. "no CUDA device visible"). */
int dust_engine_available(dust_engine e, char *err, size_t errlen);
/* The device an engine runs on ("NVIDIA H100 ..., sm_90"), "host" or "none". */
const char *dust_engine_device(dust_engine e);
/* Measured peaks of the engine's device for a roofline (docs/gpu.md): memory
 * bandwidth in bytes/s and FP64 rate in flop/s; 0, or -1 with NaNs where
 * there is no device (CPU, gpu-host). */
int dust_engine_peaks(dust_engine e, double *bytes_per_s, double *flops_per_s);

typedef struct dust_sim_params {
    dust_effects effects;
    double time_step;   /* h = dt / t_c, t_c of materials[0] (§10) */
    int threads;        /* threads of the step (the engine's own team); <= 0 means 1 */
    double skin;        /* neighbour-list skin, m; <= 0 means 0.3 * smallest radius */
    size_t parallel_min; /* fewer particles than this run on one thread whatever
                            `threads` says (the result is the same); 0 means 4096 */
    dust_creation creation; /* contact creation scheme (default BOUNDARY) */
    int fixed_threads;  /* nonzero: always run on `threads`.  0 (default): `threads` is an upper
                           bound; on a machine shared with other work the step loop measures itself
                           and runs on one thread while that is faster (results are the same) */
    dust_engine engine;     /* default CPU; set-up always runs on the CPU */
} dust_sim_params;

/* Energy bookkeeping of docs/model.md §12, J.  total = sum of all other terms
 * and is conserved up to integration error. */
typedef struct dust_energy {
    double kin_trans, kin_rot;
    double u_normal, u_sliding, u_rolling, u_twisting;
    double formed;        /* E_form: sum of -U_N(delta_form) over created contacts */
    double broken;        /* E_break: U_N(-delta_c) + U_s + U_r + U_t at deletion */
    double inel_sliding;  /* work dissipated by the sliding correction (§8; booked as the
                             step's trapezoid work, engine/contact_pass.c) */
    double inel_rolling;  /* ... by the rolling correction */
    double inel_twisting; /* ... by the twist clip */
    double damping;       /* E_damp, work of the normal damping */
    double total;
} dust_energy;

/* Cumulative event counters. */
typedef struct dust_counters {
    int64_t contacts;          /* existing now */
    int64_t created, deleted;  /* cumulative */
    int64_t inel_sliding, inel_rolling, inel_twisting; /* corrections applied */
    int64_t nlist_builds;      /* neighbour-list rebuilds */
} dust_counters;

/* Largest stable h = dt/t_c for this system and set of effects: from the
 * stiffest mode of the active springs (see sim.c: stability), Verlet limit
 * dt < T_min / pi. */
double dust_stability_limit(const dust_system *sys, const dust_effects *e);

/* Creates a simulation; takes a copy of the system.  Refuses (with a message)
 * bad effects, a step beyond the stability limit, coincident or overlapping
 * particles, initial contacts stretched past breaking. */
dust_status dust_sim_new(dust_sim **out, const dust_system *sys, const dust_sim_params *p, char *err,
                         size_t errlen);
void dust_sim_destroy(dust_sim **s);

/* Advances nsteps steps.  On a non-finite value or coincident centres it
 * stops, leaves the state of the last good step boundary unspecified, and
 * returns the error with a message. */
dust_status dust_sim_step(dust_sim *s, int64_t nsteps, char *err, size_t errlen);

/* Moves the simulation to another engine, keeping its state exactly (the
 * device engine takes the CPU state, and gives it back on the way out).
 * EUNSUPPORTED with the reason when the engine cannot run here.  With a
 * device engine the read-only views below and the energies reflect the
 * device state: they are read back on demand (gpu.h), never per step. */
dust_status dust_sim_set_engine(dust_sim *s, dust_engine e, char *err, size_t errlen);
dust_engine dust_sim_engine(const dust_sim *s);

int64_t dust_sim_steps(const dust_sim *s);
double dust_sim_time(const dust_sim *s);   /* s */
double dust_sim_dt(const dust_sim *s);     /* s */
double dust_sim_t_c(const dust_sim *s);    /* s */
size_t dust_sim_n(const dust_sim *s);
int dust_sim_threads(const dust_sim *s);
/* The instruction-set level of the contact pass ("avx512", "avx2", "sse2",
 * "reference"): the best the CPU has, or the environment's DUST_SIMD.  All
 * levels give bitwise the same results. */
const char *dust_sim_simd(const dust_sim *s);
/* Steps this simulation ran on one thread although it has more, because one
 * was faster on a busy machine (dust_sim_params.fixed_threads). */
int64_t dust_sim_solo_steps(const dust_sim *s);
/* Sets dust_sim_params.fixed_threads of a running simulation (e.g. after
 * dust_sim_import); results do not depend on it. */
void dust_sim_set_fixed_threads(dust_sim *s, int fixed);
const dust_effects *dust_sim_effects(const dust_sim *s);

/* Read-only views of the state (3n doubles each, SI). */
const double *dust_sim_positions(const dust_sim *s);
const double *dust_sim_velocities(const dust_sim *s);
const double *dust_sim_spins(const dust_sim *s);
const double *dust_sim_forces(const dust_sim *s);
const double *dust_sim_torques(const dust_sim *s);
double dust_sim_mass(const dust_sim *s, size_t i);
double dust_sim_radius(const dust_sim *s, size_t i);
double dust_sim_inertia(const dust_sim *s, size_t i);

/* Mutable access for tests and kinematic drives: velocities and spins may be
 * overwritten between steps (positions are managed by the integrator). */
double *dust_sim_velocities_mut(dust_sim *s);
double *dust_sim_spins_mut(dust_sim *s);

/* Energies of the current state (a pass over particles and contacts). */
void dust_sim_energy(const dust_sim *s, dust_energy *e);
/* Only the booked terms of dust_sim_energy (formed, broken, inelastic_*,
 * damping: the same values), the others 0: no pass over the state, and with
 * a device engine nothing read back (the per-step summary, as the counters). */
void dust_sim_booked(const dust_sim *s, dust_energy *e);
void dust_sim_counters(const dust_sim *s, dust_counters *c);

/* Current contacts as (i, j) pairs in canonical order (sorted by i, then j).
 * Writes at most cap pairs into pairs (2 ints each) and returns the count of
 * existing contacts (which may exceed cap). */
size_t dust_sim_contacts(const dust_sim *s, int32_t *pairs, size_t cap);

/* Per-contact detail for tests and analysis: the k-th contact in canonical
 * order.  Fields that belong to an effect that is off are zero. */
typedef struct dust_contact_info {
    int32_t i, j;
    double delta;        /* overlap r_i + r_j - d, m */
    double a;            /* contact radius, m */
    double ni[3], nj[3]; /* pointers (lab frame) */
    double phi_t;        /* twist angle, rad */
    double force_i[3];   /* total force on i, N */
    double torque_i[3], torque_j[3]; /* N m */
} dust_contact_info;
dust_status dust_sim_contact_info(const dust_sim *s, size_t k, dust_contact_info *out);

/* ------------------------------------------------------ state export */

/* Everything needed to continue a simulation bit for bit, as plain arrays
 * (for checkpoints; core/ has no file format).  Particle arrays hold 3
 * doubles per particle; contacts are in canonical order (sorted by i, then
 * j) with their history; a history array is NULL when the effect that
 * needs it is off.  The engine draws no random numbers after set-up, so the
 * random state of a run is its scene's seed.  Arrays are owned by the state
 * (dust_state_free). */
typedef struct dust_state {
    /* configuration */
    dust_effects effects;
    int n_materials;
    dust_material materials[DUST_MAX_MATERIALS];
    double time_step;        /* h = dt / t_c */
    double skin;             /* m */
    dust_creation creation;
    /* clock */
    int64_t step;
    double time;             /* s */
    /* particles; the particle index is its id */
    size_t n;
    double *x, *v, *w;       /* m, m/s, rad/s */
    double *f, *t;           /* force and torque of the last step, N and N m
                                (the next step's opening half kick uses them) */
    double *x_ref;           /* positions at the last neighbour-list build, m */
    uint8_t *material;
    /* contacts */
    size_t n_contacts;
    int32_t *pairs;          /* 2 per contact, (i, j), i < j */
    double *sqrt_q;          /* JKR: sqrt(a/a0) of the last step (Newton start) */
    double *ni, *nj;         /* sliding/rolling: pointers, 3 per contact */
    double *phi, *nc_prev;   /* twisting: angle (rad), normal of the last step (3) */
    double *f_damp;          /* damping: damping force of the last step, N */
    /* bookkeeping */
    double e_formed, e_broken, e_inel_sliding, e_inel_rolling, e_inel_twisting, e_damping; /* J */
    dust_counters counters;
} dust_state;

/* Exports the state (allocates the arrays). */
dust_status dust_sim_export(const dust_sim *s, dust_state *out);
void dust_state_free(dust_state *st);

/* A simulation that continues exactly where the exported one stopped, with
 * any thread count.  Checks the state (sizes, finite values, canonical and
 * reachable contacts) and refuses a bad one with a message. */
dust_status dust_sim_import(dust_sim **out, const dust_state *st, int threads, char *err, size_t errlen);

/* 64-bit content hash (FNV-1a over every field, in a fixed order), to check
 * that a state read back equals the one written. */
uint64_t dust_state_hash(const dust_state *st);

/* ------------------------------------------------------------- analysis */

/* Connected components of the contact graph (§16).  label[i] = component
 * index, components numbered by decreasing size (ties: smallest particle
 * index first).  sizes[] holds the component sizes, descending. */
typedef struct dust_fragments {
    size_t n_fragments;
    size_t *sizes;   /* n_fragments entries */
    int32_t *label;  /* n entries */
} dust_fragments;

dust_status dust_fragments_compute(size_t n, const int32_t *pairs, size_t n_pairs, dust_fragments *out);
dust_status dust_sim_fragments(const dust_sim *s, dust_fragments *out);
void dust_fragments_free(dust_fragments *f);

/* Distance (m) between the mass-weighted centres of the particles of the
 * largest fragment (label 0) that started in the target (index <
 * n_target) and in the projectile: the stopping rule's stretch test
 * (dust_stop).  NaN when the fragment holds only one of them. */
double dust_fragment_origin_separation(const dust_sim *s, const dust_fragments *f, size_t n_target);

/* Coordination number C = 2 N_contacts / N (§14). */
double dust_coordination(size_t n, size_t n_contacts);

/* One sample of a run's diagnostics time series (docs/diagnostics.md).
 * The collision axis is x: both set-ups (pair and collision) place the
 * projectile along +x and launch it along -x. */
typedef struct dust_diag {
    int64_t step;
    double time;               /* s */
    size_t n, contacts;
    size_t contacts_between;   /* contacts of a target grain with a projectile grain */
    double coordination;       /* 2 contacts / N */
    double compression_length; /* m: while contacts_between > 0, max(0, W_T + W_P - W), W_T and
                                  W_P the extents along x (centre +- radius) of the target's and
                                  the projectile's grains, W that of all grains; else 0.  2 r - d
                                  for two spheres.  NaN when one origin has no grains */
    double separation;         /* m: distance of the target's and the projectile's centres of
                                  mass (every grain, by origin); NaN when one has none */
    dust_energy energy;        /* dust_sim_energy, as a result's energy_final */
} dust_diag;

/* The sample of the simulation as it stands; particles [0, n_target) are
 * the target's.  Serial O(N + contacts) passes in a fixed order: the same
 * for any thread count or engine.  DUST_EINVAL when n_target > N. */
dust_status dust_sim_diagnostics(const dust_sim *s, size_t n_target, dust_diag *out);

/* ------------------------------------------------------------ scenes */

typedef enum dust_setup_kind { DUST_SETUP_PAIR = 0, DUST_SETUP_COLLISION = 1 } dust_setup_kind;

typedef enum dust_spacing {
    DUST_SPACING_EQUILIBRIUM = 0, /* d_nn = 2 r1 - delta_0 (default) */
    DUST_SPACING_TOUCHING = 1     /* d_nn = 2 r1 */
} dust_spacing;

/* Which lattice sites a CPE cut keeps (docs/model.md §14.2, §18.3). */
typedef enum dust_cpe_cut {
    DUST_CUT_CENTRE = 0, /* the site's centre inside R_agg (default) */
    DUST_CUT_WHOLE = 1   /* the whole grain inside: |x| + r1 <= R_agg */
} dust_cpe_cut;

/* The close-packed lattice a CPE aggregate is extracted from (docs/model.md
 * §14.1, §18.3): both have 12 nearest neighbours at d_nn and a site at the
 * centre; they differ from the third neighbour shell on (fcc: ABC stacking
 * of triangular layers, hcp: ABAB). */
typedef enum dust_cpe_lattice {
    DUST_LATTICE_FCC = 0, /* face-centred cubic (default) */
    DUST_LATTICE_HCP = 1  /* hexagonal close packing */
} dust_cpe_lattice;

/* A particle set read from a file (defined with the builders below). */
typedef struct dust_particle_set dust_particle_set;

/* Fields documented as "NaN = default" are resolved by dust_scene_resolve. */
typedef struct dust_pair_setup {
    double relative_velocity; /* approach speed, m/s (> 0) */
    double gap;               /* initial surface gap, m; NaN: v dt (10 + 1/2), touching at mid-step */
    double offset;            /* lateral offset of j along +y, m (0: head-on) */
    double spin_i[3], spin_j[3]; /* rad/s */
} dust_pair_setup;

/* Which particles of a file the "file" method keeps. */
typedef enum dust_select {
    DUST_SELECT_ALL = 0,     /* every particle; the set must be one connected cluster */
    DUST_SELECT_LARGEST = 1  /* the largest connected cluster (a remnant: §16 N_lar) */
} dust_select;

#define DUST_AGGREGATE_NAME_MAX 16 /* method names */
#define DUST_SOURCE_PATH_MAX 256   /* file paths of the "file" method */
#define DUST_JOB_ID_MAX 65         /* job ids: [A-Za-z0-9_-], at most 64 */

/* How one aggregate is made.  `method` names a registered method
 * (dust_aggregate_method_registered; "" means "cpe"); each reads its own
 * fields and ignores the rest:
 *   cpe   radius_over_r1, filling_factor, spacing, coordination_number, cut, lattice (§14)
 *   bpca  n_particles, spacing   (ballistic particle-cluster aggregation)
 *   bcca  n_particles, spacing   (ballistic cluster-cluster aggregation)
 *   file  path or job, select, contact_tolerance (a particle set read by
 *         the caller, see dust_particle_set)
 *   compressed  from_method, from_n_particles, from_spacing (the fluffy
 *         bpca or bcca aggregate), filling_factor (the target phi(R_c)),
 *         wall_speed (aggregates/compressed.c)
 * and every method the material: material_set ? material : the scene's,
 * and relax (dust_aggregate_relax after the build).
 * The first three members keep their order, so {R, phi, spacing} still
 * initialises a CPE parameter set. */
typedef struct dust_aggregate_params {
    double radius_over_r1;    /* cpe: R_agg / r1 */
    double filling_factor;    /* cpe: phi, in (0, 0.74] */
    dust_spacing spacing;     /* cpe, bpca, bcca: bond length 2 r1 - delta_0 or 2 r1 */
    double coordination_number; /* cpe: target mean C (extraction tuned to it, +-0.1);
                                   NaN or 0: none (plain random extraction) */
    uint64_t n_particles;     /* bpca, bcca: N exactly */
    char path[DUST_SOURCE_PATH_MAX]; /* file: a CSV, H5MD snapshot or checkpoint file, or a run
                                        directory (its newest valid checkpoint); "" unless set */
    char job[DUST_JOB_ID_MAX];       /* file: a job of the job server (its final checkpoint) */
    dust_select select;       /* file: all particles or the largest cluster */
    double contact_tolerance; /* file: pairs with d < r_i + r_j + tol are contacts when the file
                                 has no contact list, m; NaN: 0.1 delta_c of the pair, or 0.99
                                 delta_c for a simulation's state (dust_particle_set.run_state) */
    char method[DUST_AGGREGATE_NAME_MAX];
    bool material_set;        /* false: the scene's material */
    char material_name[DUST_MATERIAL_NAME_MAX]; /* a preset name or "custom" */
    dust_material material;
    dust_cpe_cut cut;         /* cpe: which sites the cut keeps (0: centre inside, the default) */
    dust_cpe_lattice lattice; /* cpe: fcc (0, the default) or hcp */
    /* Appended (issue 24); zero (memset) means the default everywhere. */
    bool relax;               /* any method: relax the built aggregate to rest (dust_aggregate_relax)
                                 before the collision; false (default): as built */
    char from_method[DUST_AGGREGATE_NAME_MAX]; /* compressed: the fluffy aggregate, "bpca" or "bcca" */
    uint64_t from_n_particles; /* compressed: its N (the N of the result) */
    dust_spacing from_spacing; /* compressed: its bond length */
    double wall_speed;        /* compressed: inward speed of the spherical wall, m/s, in [0.01, 100];
                                 NaN or 0: the default DUST_COMPRESS_WALL_SPEED */
    /* compressed: filling_factor (above) is the target phi(R_c), in (0, 0.64] */
} dust_aggregate_params;

typedef struct dust_collision_setup {
    double relative_velocity; /* v_col, m/s (> 0) */
    double impact_parameter;  /* b_imp along +y, m */
    double gap;               /* smallest surface gap g, m; NaN: 0.5 r1 */
    double crossing_radius;   /* R_agg of T_R = R_agg / v (§16), m; NaN: the target's radius
                                 (dust_scene_crossing_time) */
    uint64_t seed;
    dust_aggregate_params aggregate;      /* target A */
    bool projectile_differs;              /* false: projectile uses `aggregate` too */
    dust_aggregate_params projectile;     /* projectile B when projectile_differs */
} dust_collision_setup;

/* The stopping rule (§16, strengthened; core/job/outcome.c).  At every check
 * the outcome is decided when (a) t >= min_time, (b) the last quiet_window
 * saw no event, and (c) one fragment remains, or every other fragment
 * recedes from the largest and none comes closer to it than
 * separation_gap.  Events: a contact created or deleted; a stretch of the
 * largest fragment (the separation of the centres of mass of its particles
 * that started in the target and in the projectile has risen by more than
 * stretch_tolerance since its last low: the two are coming apart through a
 * bridge); a check interval whose inelastic work (sliding, rolling,
 * twisting) exceeds dissipation_rate E_kin(0) (interval / T_R) (a contact
 * network still yielding at its limits creates and deletes no contacts).
 * `events` says which contact events count: every contact created or
 * deleted anywhere (DUST_EVENTS_ALL, the default), or only those that can
 * change the outcome (DUST_EVENTS_OUTCOME): a change of the set of
 * contacts between a target grain and a projectile grain, or of the
 * fragments (their number, or the size of the largest).  In a large
 * undamped aggregate some internal contact is made or broken somewhere
 * every fraction of T_R, which holds an ALL decision back although nothing
 * that decides the outcome moves (docs/stopping.md).
 * A job records the first check at which the outcome was decided
 * (dust_result.decision) whether or not it stops there: a run with
 * when_decided false gives both the decided and the full-length answer. */
typedef enum dust_stop_events {
    DUST_EVENTS_ALL = 0,    /* every contact created or deleted (default) */
    DUST_EVENTS_OUTCOME = 1 /* contacts between target and projectile grains, and the fragments */
} dust_stop_events;

typedef struct dust_stop {
    double max_time;        /* s; NaN: t_touch + 10 T_R */
    bool when_decided;      /* stop as soon as the outcome is decided (§16) */
    double check_interval;  /* s; NaN: 0.01 T_R */
    double min_time;        /* s; NaN: t_touch + 2 T_R */
    double quiet_window;    /* s; NaN: 0.5 T_R */
    double separation_gap;  /* m; NaN: 0.5 r1 */
    double stretch_tolerance; /* m; NaN: 0.05 r1; +inf: no stretch test */
    double dissipation_rate;  /* 1 (E_kin(0) per T_R); NaN: 0.05; +inf: no dissipation test */
    dust_stop_events events;  /* which contact events count (above); default ALL */
} dust_stop;

typedef struct dust_scene {
    dust_material material;
    char material_name[DUST_MATERIAL_NAME_MAX]; /* a preset name or "custom" (informational);
                                                   also the aggregates' material unless they set their own */
    dust_effects effects;
    dust_setup_kind kind;
    dust_pair_setup pair;
    dust_collision_setup collision;
    double time_step;       /* h = dt / t_c; NaN: default 0.05 (docs/accuracy.md) */
    dust_creation creation; /* contact creation scheme; dust_scene_default: SUBSTEP */
    dust_stop stop;
    dust_engine engine;     /* which engine runs the steps (default CPU); not physics: a
                               checkpoint of one engine resumes on another */
} dust_scene;

/* A scene with every default unset (NaN) and the full model: fill in
 * material, kind and the setup's velocity, then resolve. */
dust_scene dust_scene_default(void);

/* Fills every default (NaN field) from the others and checks the physics
 * (ranges, stability).  Idempotent.  A collision whose target is read from
 * a file is resolved but for setup.crossing_radius and the stop defaults
 * that follow from T_R (they stay NaN): those need the particle set
 * (dust_scene_resolve_loaded). */
dust_status dust_scene_resolve(dust_scene *sc, char *err, size_t errlen);

/* T_R = R_agg / v (collision) or r1 / v (pair), at least 10 t_c (so that
 * the stopping windows outlast a contact at extreme speeds), and
 * t_touch = g / v, s.  R_agg of a collision is collision.crossing_radius,
 * by default the target's radius: radius_over_r1 r1 (cpe), the
 * characteristic radius expected for N (bpca, bcca;
 * dust_aggregate_radius_estimate), or the measured characteristic radius
 * of the particles read (file, dust_scene_resolve_loaded); r1 is the
 * radius of the target's material. */
double dust_scene_crossing_time(const dust_scene *sc);
double dust_scene_touch_time(const dust_scene *sc);

/* dust_scene_resolve for a scene whose aggregates may be read from files:
 * an unset crossing_radius of a "file" target becomes the characteristic
 * radius R_c of the aggregate built from loaded[0] first. */
dust_status dust_scene_resolve_loaded(dust_scene *sc, const dust_particle_set *const loaded[2], char *err,
                                      size_t errlen);

/* The parameters of the target (which = 0) or projectile (1) of a
 * collision scene (the projectile's are the target's unless
 * projectile_differs), and the material its particles are made of (the
 * aggregate's own, or the scene's). */
const dust_aggregate_params *dust_scene_aggregate(const dust_scene *sc, int which);
const dust_material *dust_scene_aggregate_material(const dust_scene *sc, int which);

/* The time-unit material of a scene: the target's material in a
 * collision, the scene's material in a pair scene.  t_c and the time step
 * are in its units (the engine's materials[0]). */
const dust_material *dust_scene_unit_material(const dust_scene *sc);

/* Particles a scene will have: exact for cpe, bpca and bcca aggregates and
 * pair scenes; a "file" aggregate counts 0 (its size is known only once
 * it is read). */
double dust_scene_particle_estimate(const dust_scene *sc);

/* The same, with what the caller knows of the "file" aggregates: file_n[k]
 * particles for the target (k = 0) and the projectile (1) when it is a
 * file aggregate (a projectile that is the target again takes file_n[0]);
 * NaN, 0 or a negative count: unknown, counts 0.  file_n NULL: none known.
 * The job server fills it from the source job of a "job" remnant. */
double dust_scene_particle_estimate_files(const dust_scene *sc, const double file_n[2]);

/* ---------------------------------------------------- builders (set-up) */

/* Deterministic random numbers (xoshiro256**, seeded by splitmix64); streams
 * derive from (seed, stream id) so A and B aggregates are independent. */
typedef struct dust_rng {
    uint64_t s[4];
} dust_rng;
void dust_rng_seed(dust_rng *r, uint64_t seed, uint64_t stream);
uint64_t dust_rng_next(dust_rng *r);
double dust_rng_uniform(dust_rng *r);              /* [0, 1) */
uint64_t dust_rng_below(dust_rng *r, uint64_t n);  /* [0, n), unbiased */

/* What a builder reports about one aggregate.  Every method fills n,
 * contacts, coordination, histogram, components and the three structure
 * numbers; the rest belongs to one method (0 elsewhere).
 *   R_g  radius of gyration sqrt(sum m_i |x_i - X|^2 / sum m_i), X the centre
 *        of mass;
 *   R_c  characteristic radius sqrt(5/3) R_g (the radius of the homogeneous
 *        sphere with the same R_g; Mukai et al. 1992, A&A 262, 315);
 *   phi  filling factor by R_c: sum r_i^3 / R_c^3;
 *   the radial profile: counts and filling factors in five equal-volume
 *        shells of radius R_p about X (a uniform sphere of radius R_p has
 *        equal counts). */
#define DUST_COMPRESS_ROWS 16       /* rows of a compressed aggregate's P(phi) table */
#define DUST_COMPRESS_WALL_SPEED 2.0 /* m/s, the default wall speed of "compressed" */
#define DUST_COMPRESS_PHI_MAX 0.64   /* random close packing: the highest target */
typedef struct dust_aggregate_report {
    size_t n;                 /* particles */
    size_t sites;             /* cpe: lattice sites inside the cut */
    size_t contacts;          /* initial contacts */
    double coordination;      /* 2 contacts / n */
    double coordination_interior; /* cpe: over particles with |x| < R_agg - 4 r1 */
    size_t histogram[13];     /* particles with k contacts, k = 0..12 (12: 12 or more) */
    size_t components;        /* connected components (1) */
    size_t removal_skips;     /* cpe: draws rejected to keep connectivity */
    double radius_of_gyration;    /* R_g, m */
    double characteristic_radius; /* R_c, m */
    double filling_factor;        /* phi(R_c) */
    double profile_radius;        /* R_p of the radial profile: cpe R_agg, else the largest |x_i - X|, m */
    size_t profile[5];            /* particles in five equal-volume shells of radius R_p about X,
                                     inner to outer (|x_i - X| in [R_p ((s)/5)^(1/3), R_p ((s+1)/5)^(1/3));
                                     beyond R_p: the outer one) */
    double profile_filling[5];    /* the shells' filling factors: sum r_i^3 / (R_p^3 / 5) */
    double extraction_bias;   /* cpe with a coordination target: the bias beta of the extraction */
    size_t misses;            /* bpca, bcca: trajectories drawn again (missed the cluster, or
                                 their sticking point came within 2 r1 of a second grain) */
    size_t source_particles;  /* file: particles read, before select */
    uint64_t source_hash;     /* file: dust_particle_set_hash of what was read */
    /* relax (any method with "relax": true; compressed always) */
    size_t relax_steps;       /* steps of the last relaxation to rest; 0: not relaxed */
    double relax_kinetic;     /* its final kinetic energy per grain / (F_c delta_c) */
    /* compressed: the compression (aggregates/compressed.c) */
    double source_filling_factor;  /* phi(R_c) of the fluffy aggregate before compression */
    size_t compress_passes;   /* wall passes (each followed by a relaxation) */
    size_t compress_steps;    /* engine steps of all passes, relaxations included */
    size_t compress_rows;     /* rows of the P(phi) table used (<= DUST_COMPRESS_ROWS) */
    double compress_phi[DUST_COMPRESS_ROWS];      /* filling factor inside the wall, sum r^3 / R_w^3 */
    double compress_phi_rc[DUST_COMPRESS_ROWS];   /* phi(R_c) of the grains at the same time */
    double compress_pressure[DUST_COMPRESS_ROWS]; /* wall pressure sum |F_wall| / (4 pi R_w^2), Pa */
} dust_aggregate_report;

/* ------------------------------------------------------- relaxation */

/* Relaxation to rest (aggregates/relax.c): the aggregate alone through
 * dust_sim_new/dust_sim_step with the full model of Wada et al. (2007)
 * plus viscous normal damping (effects.damping "viscous", ratio
 * damping_ratio) and a drag on every grain's velocity and spin, v <- v
 * exp(-dt / tau) after each step (tau = drag_time t_c; it damps the
 * rolling, sliding and twisting modes that normal damping does not reach),
 * until the kinetic energy per grain, (translational + rotational) / N,
 * is below kinetic_fraction F_c delta_c of the pair of materials[0] at
 * two checks in a row (every check_every steps, the first after one interval);
 * then the tangential springs are reset (as the engine resets initial
 * contacts) and the aggregate relaxed again, at most 4 rounds, until no
 * contact overlaps by more than 2.9 delta_0.  Past max_steps it fails (DUST_EINVAL,
 * a message with the energy reached).  Then sys gets the positions, zero
 * velocities and spins and the contacts existing then (dust_sim_contacts),
 * recentred on the centre of mass.  Fields <= 0 or NaN take the defaults. */
typedef struct dust_relax_params {
    double damping_ratio;     /* zeta; default 0.3 */
    double drag_time;         /* tau / t_c; default 50 */
    double kinetic_fraction;  /* default 1e-6 (v_rms about 4 mm/s for 0.1 um ice) */
    double time_step;         /* h = dt / t_c; default 0.05 */
    int64_t check_every;      /* default 200 */
    int64_t max_steps;        /* default 2000000 */
} dust_relax_params;

typedef struct dust_relax_report {
    int64_t steps;            /* steps run */
    double kinetic_per_grain; /* J, at the end */
    double energy_scale;      /* F_c delta_c, J */
    size_t contacts_before, contacts_after;
} dust_relax_report;

/* The defaults of dust_relax_params. */
dust_relax_params dust_relax_defaults(void);

/* Relaxes sys in place (see dust_relax_params); p NULL: the defaults;
 * rep may be NULL.  On failure sys is unchanged. */
dust_status dust_aggregate_relax(dust_system *sys, const dust_relax_params *p, dust_relax_report *rep, char *err,
                                 size_t errlen);

/* A particle set read from a file, for the "file" aggregate method.
 * core/ reads no files: the caller fills this (daemon/state/particles.c
 * reads CSV through proto/particles_csv.c, and dustdem's HDF5 snapshots
 * and checkpoints) and hands it over.  Arrays are malloc'd and owned by
 * the set (dust_particle_set_free). */
struct dust_particle_set {
    size_t n;
    double *x;              /* 3n positions, m */
    double *radius;         /* n radii, m; NULL: each particle has its material's radius */
    uint8_t *species;       /* n material indices; NULL: all 0 */
    bool has_materials;     /* materials[0..n_species) are the species' constants (a checkpoint) */
    int n_species;
    dust_material materials[DUST_MAX_MATERIALS];
    bool has_contacts;      /* the contact list is known (a checkpoint); else contacts come
                               from distances (dust_aggregate_params.contact_tolerance) */
    size_t n_contacts;
    int32_t *contacts;      /* 2 per contact, (i, j) with i < j */
    uint32_t *line;         /* n: the file line each particle came from (CSV), or NULL */
    int32_t *cluster;       /* n: the connected cluster of each particle as the run that wrote the
                               file found it (a snapshot's fragment, 0 the largest), or NULL */
    bool run_state;         /* the positions are a simulation's state (a snapshot): contacts
                               there may be stretched up to delta_c, so the default
                               contact_tolerance is 0.99 delta_c of the pair */
    char origin[320];       /* what the set was read from, for messages, e.g. "agg.csv" or
                               "run/checkpoint-000000001000.h5: /particles/all/position" */
};

void dust_particle_set_free(dust_particle_set *s);

/* FNV-1a 64 over n, positions, radii, species and contacts (in that order;
 * absent arrays hash as absent): two reads of the same content agree. */
uint64_t dust_particle_set_hash(const dust_particle_set *s);

/* ------------------------------------------------ aggregate methods */

/* Every method builds one aggregate of material m into sys (allocated
 * here): exactly the N its parameters ask for (the particles kept, for
 * "file"), one connected cluster, centred on its centre of mass, at rest,
 * contacts with i < j in ascending (i, j) order, pointers along the bonds
 * (the engine sets them), reproducible bit for bit from (params, rng
 * state).  `loaded` is the particle set of the "file" method (NULL for
 * the others).  Methods are registered in aggregates/registry.c, like the effects. */
typedef dust_status (*dust_aggregate_build_fn)(const dust_aggregate_params *p, const dust_material *m,
                                               const dust_particle_set *loaded, dust_rng *rng, dust_system *sys,
                                               dust_aggregate_report *rep, char *err, size_t errlen);

/* i-th registered method name ("cpe", "bpca", "bcca", "file"), or NULL past
 * the end; its one-line description. */
const char *dust_aggregate_method_registered(int i);
const char *dust_aggregate_method_description(const char *name);

/* Whether the method of p reads a particle set ("file"). */
bool dust_aggregate_needs_file(const dust_aggregate_params *p);

/* Checks p against its method (names the bad field as "<path>.<field>"). */
dust_status dust_aggregate_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                 char *err, size_t errlen);

/* Builds with p's method (see dust_aggregate_build_fn). */
dust_status dust_aggregate_build(const dust_aggregate_params *p, const dust_material *m,
                                 const dust_particle_set *loaded, dust_rng *rng, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen);

/* The characteristic radius R_c expected for N grains of radius r1 by a
 * method, m: cpe R_agg; bpca and bcca from the fits of their measured
 * R_g (aggregates/bpca.c, aggregates/bcca.c); 0 for file.  Used for the
 * default stopping windows (T_R) before anything is built. */
double dust_aggregate_radius_estimate(const dust_aggregate_params *p, double r1);

/* Builds one CPE aggregate of material m centred on its centre of mass,
 * randomly oriented, into sys (allocated here; contacts i < j). */
dust_status dust_cpe_build(const dust_aggregate_params *p, const dust_material *m, dust_rng *rng, dust_system *sys,
                           dust_aggregate_report *rep, char *err, size_t errlen);

/* Two-aggregate collision of §15 / two-particle scene; sys is allocated.
 * dust_collision_build_loaded takes the particle sets of "file"
 * aggregates: loaded[0] the target's, loaded[1] the projectile's (NULL when
 * its method reads none, or when the projectile is the target's again). */
dust_status dust_collision_build(const dust_scene *sc, dust_system *sys, dust_aggregate_report *rep_a,
                                 dust_aggregate_report *rep_b, char *err, size_t errlen);
dust_status dust_collision_build_loaded(const dust_scene *sc, const dust_particle_set *const loaded[2],
                                        dust_system *sys, dust_aggregate_report *rep_a,
                                        dust_aggregate_report *rep_b, char *err, size_t errlen);
dust_status dust_pair_build(const dust_scene *sc, dust_system *sys, char *err, size_t errlen);

/* --------------------------------------------------------------- jobs */

typedef enum dust_outcome {
    DUST_OUTCOME_STICKING = 0,
    DUST_OUTCOME_BOUNCING,
    DUST_OUTCOME_FRAGMENTATION
} dust_outcome;
const char *dust_outcome_name(dust_outcome o);

typedef enum dust_stop_reason {
    DUST_STOP_NONE = 0,   /* still running */
    DUST_STOP_DECIDED,
    DUST_STOP_MAX_TIME
} dust_stop_reason;
const char *dust_stop_reason_name(dust_stop_reason r);

/* Where a job stands.  The stopping rule cannot decide before
 * stop.min_time (t_touch + 2 T_R by default) and checks only every
 * check_interval (and at max_steps), so the earliest step at which the
 * outcome can be decided is known from the set-up: decidable_step, the
 * first check step whose time is at least stop.min_time.  A decision may
 * come later (the rule also waits for a quiet window and receding
 * fragments), never earlier.  It is reported whatever stop.when_decided
 * says; only with when_decided does the run end there. */
typedef struct dust_progress {
    int64_t step, max_steps;
    double time, max_time;   /* s */
    int64_t contacts;
    size_t n_largest;        /* as of the last outcome check */
    size_t n_fragments;
    bool finished;
    bool when_decided;       /* the run ends at the first decided check (stop.when_decided) */
    bool decided;            /* the outcome has been decided (dust_decision.reached) */
    int64_t decidable_step;  /* the earliest step the rule can decide at; -1 when no check
                                up to max_steps reaches stop.min_time (never decidable) */
    double decidable_time;   /* its time, decidable_step dt, s; NaN when decidable_step is -1 */
} dust_progress;

typedef struct dust_fragment_summary {
    size_t size;
    double com_velocity[3];  /* m/s */
} dust_fragment_summary;

/* The first check at which the outcome was decided (dust_stop), and the
 * state then.  With when_decided the run stops there and these equal the
 * final fields; without, the run goes on and they are what an early stop
 * would have given (the trajectory does not depend on the rule). */
typedef struct dust_decision {
    bool reached;             /* false: never decided (yet) */
    int64_t step;
    double time;              /* s */
    size_t n_largest, n_fragments;
    double f_gro;
    dust_outcome outcome;
} dust_decision;

typedef struct dust_result {
    size_t n_total, n_target, n_projectile, n_largest;
    double f_gro;
    dust_outcome outcome;
    size_t n_fragments;
    size_t *fragments;        /* all fragment sizes, descending */
    size_t n_monomers;        /* fragments of size 1 */
    dust_fragment_summary largest[3]; /* up to 3 largest (size 0 if absent) */
    int64_t steps;
    double time;              /* s */
    double dt;                /* s */
    double t_c;               /* s */
    dust_stop_reason stopped_because;
    dust_decision decision;   /* the first decided check */
    double coordination_initial;
    dust_aggregate_report aggregates[2]; /* target, projectile (collisions) */
    int n_materials;          /* the system's material table: particle species */
    dust_material materials[DUST_MAX_MATERIALS];
    dust_energy energy_initial, energy_final;
    dust_counters counters;
    dust_engine engine;       /* the engine that ran the last steps */
    /* pair scenes */
    double relative_velocity_after; /* m/s, along the line of centres, >0 receding */
    double restitution;
    bool stuck;
} dust_result;

void dust_result_free(dust_result *r);

typedef struct dust_job dust_job;

/* Resolves a copy of the scene, builds the system and the simulation.
 * dust_job_new_loaded takes the particle sets of "file" aggregates
 * (dust_collision_build_loaded); dust_job_new refuses a scene that needs
 * one. */
dust_status dust_job_new(dust_job **out, const dust_scene *sc, int threads, char *err, size_t errlen);
dust_status dust_job_new_loaded(dust_job **out, const dust_scene *sc, const dust_particle_set *const loaded[2],
                                int threads, char *err, size_t errlen);
void dust_job_destroy(dust_job **j);

/* Advances at most max_steps steps (or to the end) and applies the stopping
 * rule at its check interval.  *finished is set when the run has ended. */
dust_status dust_job_advance(dust_job *j, int64_t max_steps, bool *finished, char *err, size_t errlen);

/* Moves the job's simulation to another engine (dust_sim_set_engine); the
 * scene keeps the engine it asked for. */
dust_status dust_job_set_engine(dust_job *j, dust_engine e, char *err, size_t errlen);

const dust_scene *dust_job_scene(const dust_job *j); /* resolved */
const dust_sim *dust_job_sim(const dust_job *j);
size_t dust_job_n_target(const dust_job *j); /* particles [0, n_target) came from the target */
dust_status dust_job_diagnostics(const dust_job *j, dust_diag *out); /* dust_sim_diagnostics of the job */
void dust_job_progress(const dust_job *j, dust_progress *p);

/* The whole job for a checkpoint: its resolved scene, set-up reports, the
 * stopping rule's state and the simulation state.  Import continues the job
 * exactly (any thread count). */
typedef struct dust_job_state {
    dust_scene scene;                 /* resolved */
    size_t n_target, n_projectile;
    dust_aggregate_report aggregates[2];
    double coordination_initial;
    dust_energy energy_initial;
    int64_t max_steps, check_every, next_check, seen_events;
    double t_last_event;              /* s; -inf before the first contact event */
    double t_last_stretch;            /* s; -inf before the first stretch event */
    double stretch_low;               /* m; NaN while the largest fragment has one origin */
    double t_last_dissipation;        /* s; -inf before the first dissipation event */
    double inelastic_prev;            /* J; inelastic work at the last check */
    size_t n_largest, n_fragments;    /* as of the last check */
    bool finished;
    dust_stop_reason reason;
    dust_decision decision;
    dust_state sim;
} dust_job_state;

dust_status dust_job_export(const dust_job *j, dust_job_state *out);
dust_status dust_job_import(dust_job **out, const dust_job_state *st, int threads, char *err, size_t errlen);
void dust_job_state_free(dust_job_state *st);

/* Result of the current state (final once finished). wall_seconds is the
 * caller's business. */
dust_status dust_job_result(const dust_job *j, dust_result *r, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* DUST_H */
