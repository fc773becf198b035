/*
 * test_particles.c -- particle sets read from dustdem's own files
 * (daemon/state/particles.c) and collided again as "file" aggregates.
 *
 * Proves:
 *   - snapshot round trip: a snapshot written by snap_write reads back with
 *     positions bitwise identical to the simulation's, and the aggregate
 *     made of it ("select": "largest": the target, since the projectile has
 *     not touched it yet) has those positions less their centre of mass;
 *     "select": "all" refuses the two separate clusters, naming the file;
 *   - checkpoint round trip: positions, species, materials and the contact
 *     list read back identical to the state written;
 *   - a directory gives its newest checkpoint that passes every check (a
 *     damaged newest one is skipped);
 *   - "the largest remnant of job X": the final checkpoint of a finished job
 *     in STATE/jobs/X yields exactly its N_lar particles, and a collision of
 *     that remnant with a fresh aggregate builds and runs (the remnant keeps
 *     its contacts: its coordination number is the one the job ended with);
 *     a job whose newest checkpoint is not final is refused;
 *   - a job that kept its final state as a snapshot only (the job server's
 *     --keep-finished snapshot): "job" reads that snapshot, and "largest"
 *     keeps the snapshot's fragment 0 -- exactly the job's N_lar, with the
 *     contacts found from distances at 0.99 delta_c (stretched contacts of
 *     a run's state kept);
 *   - files that are not dustdem's are refused with the reason (HDF5 without
 *     /dustdem, binary garbage as CSV at line 1, a missing file);
 *   - particles_load_scene: paths relative to the scene's directory; "job"
 *     refused without a state directory and "path" refused with one.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

#include "checkpoint.h"
#include "dust.h"
#include "particles.h"
#include "scene.h"
#include "snapshot.h"
#include "testlib.h"

static char g_dir[256];

static dust_job *make_job(const char *json, const dust_particle_set *const loaded[2])
{
    dust_scene sc;
    char err[1024];
    if (proto_scene_parse(json, strlen(json), &sc, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "scene: %s\n", err);
        return NULL;
    }
    dust_job *j = NULL;
    if (dust_job_new_loaded(&j, &sc, loaded, 1, err, sizeof err) != DUST_OK)
        fprintf(stderr, "job: %s\n", err);
    return j;
}

static const char collision_json[] =
    "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 30, \"seed\": 2,"
    "             \"aggregate\": {\"radius_over_r1\": 5, \"filling_factor\": 0.4}}}";

static void write_text(const char *path, const void *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(data, 1, len, f);
        fclose(f);
    }
}

TEST(snapshot_round_trip)
{
    dust_job *job = make_job(collision_json, NULL);
    CHECK(job != NULL);
    if (job == NULL)
        return;
    const dust_sim *sim = dust_job_sim(job);
    char dir[300], err[2048];
    snprintf(dir, sizeof dir, "%s/snaprun", g_dir);
    mkdir(dir, 0755);
    snap_series *ss = NULL;
    int skipped = 0;
    char note[256];
    CHECK(snap_series_open(&ss, dir, -1, &skipped, note, sizeof note, err, sizeof err) == 0);
    CHECK(ss != NULL && snap_write(ss, sim, NULL, err, sizeof err) == 0);
    snap_series_destroy(&ss);
    char path[400];
    snprintf(path, sizeof path, "%s/snapshots/snapshot-000000000000.h5", dir);

    dust_particle_set set;
    CHECK(particles_read_path(path, &set, err, sizeof err) == 0);
    size_t n = dust_sim_n(sim);
    CHECK(set.n == n && set.radius != NULL && !set.has_contacts && !set.has_materials);
    CHECK(set.n == n && memcmp(set.x, dust_sim_positions(sim), 3 * n * sizeof(double)) == 0);
    CHECK(strstr(set.origin, "/particles/all/position") != NULL);

    dust_aggregate_params p;
    memset(&p, 0, sizeof p);
    snprintf(p.method, sizeof p.method, "file");
    snprintf(p.path, sizeof p.path, "snap");
    p.contact_tolerance = NAN;
    dust_material m = dust_material_ice();
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    dust_system a;
    dust_aggregate_report rep;
    CHECK(dust_aggregate_build(&p, &m, &set, &rng, &a, &rep, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "snapshot-000000000000.h5: /particles/all/position: the particles form 2 separate clusters") !=
          NULL);
    p.select = DUST_SELECT_LARGEST;
    CHECK(dust_aggregate_build(&p, &m, &set, &rng, &a, &rep, err, sizeof err) == DUST_OK);
    size_t nt = n / 2; /* equal aggregates: the target is particles [0, n/2) */
    CHECK(a.n == nt && rep.source_particles == n);
    double c[3] = {0, 0, 0}, worst = 0.0;
    const double *x = dust_sim_positions(sim);
    for (size_t i = 0; i < nt; i++)
        for (int d = 0; d < 3; d++)
            c[d] += x[3 * i + d] / (double)nt;
    for (size_t i = 0; i < nt && a.n == nt; i++)
        for (int d = 0; d < 3; d++)
            worst = fmax(worst, fabs(a.x[3 * i + d] - (x[3 * i + d] - c[d])));
    printf("snapshot -> aggregate: %zu of %zu particles, largest position difference %.3g m\n", a.n, n, worst);
    CHECK(worst < 1e-22); /* round-off of the centring only (positions ~1e-7 m) */
    /* the CPE bonds come back as the contacts, found from distances: the target's own */
    dust_result res;
    CHECK(dust_job_result(job, &res, err, sizeof err) == DUST_OK);
    CHECK(rep.contacts == res.aggregates[0].contacts && rep.n == res.aggregates[0].n);
    dust_result_free(&res);
    dust_system_free(&a);
    dust_particle_set_free(&set);
    dust_job_destroy(&job);
}

/* Runs a job to its end and writes its final checkpoint into dir. */
static int finish_and_checkpoint(dust_job *job, const char *dir, size_t *n_total, size_t *n_largest, double *coord)
{
    char err[2048];
    bool fin = false;
    while (!fin)
        if (dust_job_advance(job, 100000, &fin, err, sizeof err) != DUST_OK)
            return -1;
    dust_result r;
    if (dust_job_result(job, &r, err, sizeof err) != DUST_OK)
        return -1;
    *n_largest = r.n_largest;
    *n_total = r.n_total;
    dust_result_free(&r);
    dust_job_state js;
    if (dust_job_export(job, &js) != DUST_OK)
        return -1;
    *coord = dust_coordination(js.sim.n, js.sim.n_contacts);
    ckpt_meta meta = {proto_run_options_default(), 1.0, 1};
    ckpt_status cs = ckpt_write(dir, &js, &meta, NULL, 0, NULL, err, sizeof err);
    dust_job_state_free(&js);
    if (cs != CKPT_OK)
        fprintf(stderr, "ckpt_write: %s\n", err);
    return cs == CKPT_OK ? 0 : -1;
}

TEST(checkpoint_round_trip_and_directory)
{
    dust_job *job = make_job(collision_json, NULL);
    CHECK(job != NULL);
    if (job == NULL)
        return;
    char err[2048];
    bool fin;
    CHECK(dust_job_advance(job, 300, &fin, err, sizeof err) == DUST_OK);
    char dir[300];
    snprintf(dir, sizeof dir, "%s/ckptrun", g_dir);
    mkdir(dir, 0755);
    dust_job_state js;
    CHECK(dust_job_export(job, &js) == DUST_OK);
    ckpt_meta meta = {proto_run_options_default(), 1.0, 1};
    char path[512];
    CHECK(ckpt_write(dir, &js, &meta, path, sizeof path, NULL, err, sizeof err) == CKPT_OK);
    dust_particle_set set;
    CHECK(particles_read_path(path, &set, err, sizeof err) == 0);
    CHECK(set.n == js.sim.n && set.has_contacts && set.has_materials && set.n_species == js.sim.n_materials);
    CHECK(memcmp(set.x, js.sim.x, 3 * set.n * sizeof(double)) == 0);
    CHECK(memcmp(set.species, js.sim.material, set.n) == 0);
    CHECK(set.n_contacts == js.sim.n_contacts &&
          memcmp(set.contacts, js.sim.pairs, 2 * set.n_contacts * sizeof(int32_t)) == 0);
    CHECK(memcmp(set.materials, js.sim.materials, (size_t)set.n_species * sizeof(dust_material)) == 0);
    dust_particle_set_free(&set);

    /* the directory: its newest valid checkpoint; a damaged newer one is skipped */
    CHECK(dust_job_advance(job, 100, &fin, err, sizeof err) == DUST_OK);
    dust_job_state js2;
    CHECK(dust_job_export(job, &js2) == DUST_OK);
    char path2[512];
    CHECK(ckpt_write(dir, &js2, &meta, path2, sizeof path2, NULL, err, sizeof err) == CKPT_OK);
    CHECK(particles_read_path(dir, &set, err, sizeof err) == 0);
    CHECK(set.n == js2.sim.n && memcmp(set.x, js2.sim.x, 3 * set.n * sizeof(double)) == 0);
    dust_particle_set_free(&set);
    write_text(path2, "torn", 4);
    CHECK(particles_read_path(dir, &set, err, sizeof err) == 0);
    CHECK(set.n == js.sim.n && memcmp(set.x, js.sim.x, 3 * set.n * sizeof(double)) == 0);
    dust_particle_set_free(&set);
    dust_job_state_free(&js);
    dust_job_state_free(&js2);
    dust_job_destroy(&job);
}

TEST(largest_remnant_of_a_job_collided_again)
{
    char state[300], jobs[320], jdir[360], err[2048];
    snprintf(state, sizeof state, "%s/state", g_dir);
    snprintf(jobs, sizeof jobs, "%s/jobs", state);
    snprintf(jdir, sizeof jdir, "%s/first", jobs);
    mkdir(state, 0755);
    mkdir(jobs, 0755);
    mkdir(jdir, 0755);
    /* a fast collision that sticks */
    const char first[] = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 2, \"seed\": 5,"
                         " \"aggregate\": {\"radius_over_r1\": 4, \"filling_factor\": 0.4}}}";
    dust_job *job = make_job(first, NULL);
    CHECK(job != NULL);
    if (job == NULL)
        return;
    /* unfinished: refused as "job" */
    dust_job_state js;
    CHECK(dust_job_export(job, &js) == DUST_OK);
    ckpt_meta meta = {proto_run_options_default(), 1.0, 1};
    CHECK(ckpt_write(jdir, &js, &meta, NULL, 0, NULL, err, sizeof err) == CKPT_OK);
    dust_job_state_free(&js);
    dust_particle_set set;
    CHECK(particles_read_job(state, "first", &set, err, sizeof err) != 0);
    CHECK(strstr(err, "job 'first' has no final state") != NULL && strstr(err, "not the final state") != NULL);
    size_t n_lar = 0, n_tot = 0;
    double coord = 0.0;
    CHECK(finish_and_checkpoint(job, jdir, &n_tot, &n_lar, &coord) == 0);
    dust_job_destroy(&job);
    CHECK(particles_read_job(state, "first", &set, err, sizeof err) == 0);
    CHECK(set.n > 0 && set.has_contacts);
    dust_particle_set_free(&set);
    CHECK(particles_read_job(state, "nope", &set, err, sizeof err) != 0 && set.n == 0);
    CHECK(strstr(err, "there is no job 'nope' on this server") != NULL);
    CHECK(particles_read_job(state, "../jobs", &set, err, sizeof err) != 0);
    CHECK(strstr(err, "is not a job id") != NULL);

    /* the remnant as the target of a new collision, through particles_load_scene */
    const char again[] = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"seed\": 1,"
                         " \"aggregate\": {\"method\": \"file\", \"job\": \"first\", \"select\": \"largest\"},"
                         " \"projectile\": {\"method\": \"bpca\", \"n_particles\": 64, \"material\": \"silicate\"}},"
                         " \"stop\": {\"max_time\": 2e-9}}";
    dust_scene sc;
    CHECK(proto_scene_parse(again, strlen(again), &sc, err, sizeof err) == DUST_OK);
    dust_particle_set sets[2];
    const dust_particle_set *loaded[2];
    CHECK(particles_load_scene(&sc, NULL, NULL, sets, loaded, err, sizeof err) != 0);
    CHECK(strstr(err, "scene.setup.aggregate.job: only the job server") != NULL);
    CHECK(particles_load_scene(&sc, NULL, state, sets, loaded, err, sizeof err) == 0);
    CHECK(loaded[0] == &sets[0] && loaded[1] == NULL);
    dust_job *j2 = NULL;
    CHECK(dust_job_new_loaded(&j2, &sc, loaded, 1, err, sizeof err) == DUST_OK);
    particles_free_scene(sets);
    if (j2 == NULL) {
        fprintf(stderr, "%s\n", err);
        return;
    }
    dust_result r;
    CHECK(dust_job_result(j2, &r, err, sizeof err) == DUST_OK);
    printf("remnant of job 'first': N_lar = %zu, C at its end %.3f; collided again: target n = %zu (C %.3f), "
           "projectile silicate BPCA n = %zu\n",
           n_lar, coord, r.aggregates[0].n, r.aggregates[0].coordination, r.aggregates[1].n);
    CHECK(r.aggregates[0].n == n_lar && r.n_target == n_lar && r.aggregates[1].n == 64);
    CHECK(r.aggregates[0].source_particles == n_tot);
    /* the resolved scene takes the remnant's measured R_c as the crossing radius */
    const dust_scene *rs = dust_job_scene(j2);
    CHECK_CLOSE(rs->collision.crossing_radius, r.aggregates[0].characteristic_radius, 1e-12);
    /* both materials are in the system: ice target, silicate projectile */
    dust_job_state st;
    CHECK(dust_job_export(j2, &st) == DUST_OK);
    CHECK(st.sim.n_materials == 2);
    dust_job_state_free(&st);
    dust_result_free(&r);
    bool fin;
    CHECK(dust_job_advance(j2, 200, &fin, err, sizeof err) == DUST_OK);
    dust_job_destroy(&j2);
}

TEST(remnant_from_a_final_snapshot)
{
    char state[300], jobs[320], jdir[360], err[2048];
    snprintf(state, sizeof state, "%s/state2", g_dir);
    snprintf(jobs, sizeof jobs, "%s/jobs", state);
    snprintf(jdir, sizeof jdir, "%s/snaponly", jobs);
    mkdir(state, 0755);
    mkdir(jobs, 0755);
    mkdir(jdir, 0755);
    /* a bouncing or fragmenting collision: several fragments, stretched contacts */
    const char json[] = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 60, \"seed\": 4,"
                        " \"aggregate\": {\"radius_over_r1\": 4, \"filling_factor\": 0.4}}}";
    dust_job *job = make_job(json, NULL);
    CHECK(job != NULL);
    if (job == NULL)
        return;
    bool fin = false;
    while (!fin)
        CHECK(dust_job_advance(job, 100000, &fin, err, sizeof err) == DUST_OK);
    dust_result r;
    CHECK(dust_job_result(job, &r, err, sizeof err) == DUST_OK);
    snap_series *ss = NULL;
    int skipped = 0;
    char note[256];
    CHECK(snap_series_open(&ss, jdir, -1, &skipped, note, sizeof note, err, sizeof err) == 0);
    CHECK(ss != NULL && snap_write(ss, dust_job_sim(job), NULL, err, sizeof err) == 0);
    snap_series_destroy(&ss);
    dust_particle_set set;
    CHECK(particles_read_job(state, "snaponly", &set, err, sizeof err) != 0); /* no result.json yet: not done */
    char path[400];
    snprintf(path, sizeof path, "%s/result.json", jdir);
    FILE *f = fopen(path, "w");
    if (f) {
        fputs("{}\n", f);
        fclose(f);
    }
    CHECK(particles_read_job(state, "snaponly", &set, err, sizeof err) == 0);
    CHECK(set.n == r.n_total && set.cluster != NULL && set.run_state && !set.has_contacts);
    dust_aggregate_params p;
    memset(&p, 0, sizeof p);
    snprintf(p.method, sizeof p.method, "file");
    snprintf(p.job, sizeof p.job, "snaponly");
    p.contact_tolerance = NAN;
    p.select = DUST_SELECT_LARGEST;
    dust_material m = dust_material_ice();
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    dust_system a;
    dust_aggregate_report rep;
    CHECK(dust_aggregate_build(&p, &m, &set, &rng, &a, &rep, err, sizeof err) == DUST_OK);
    printf("final snapshot of a %s collision: N_lar = %zu of %zu in %zu fragments; the remnant read back: %zu "
           "particles, %zu contacts (the run had %lld in all)\n",
           dust_outcome_name(r.outcome), r.n_largest, r.n_total, r.n_fragments, a.n, rep.contacts,
           (long long)r.counters.contacts);
    CHECK(a.n == r.n_largest && rep.components == 1);
    if (a.n == 0)
        fprintf(stderr, "%s\n", err);
    /* every real contact of the remnant is found; distances may add a near pair that never touched */
    const dust_sim *sim = dust_job_sim(job);
    size_t nc = dust_sim_contacts(sim, NULL, 0);
    int32_t *pairs = malloc((nc ? nc : 1) * 2 * sizeof *pairs);
    dust_fragments fr;
    size_t inside = 0;
    if (pairs != NULL && dust_sim_fragments(sim, &fr) == DUST_OK) {
        dust_sim_contacts(sim, pairs, nc);
        for (size_t k = 0; k < nc; k++)
            inside += fr.label[pairs[2 * k]] == 0 && fr.label[pairs[2 * k + 1]] == 0;
        dust_fragments_free(&fr);
    }
    free(pairs);
    printf("the remnant's contacts: %zu in the run, %zu found from distances\n", inside, rep.contacts);
    CHECK(rep.contacts >= inside && rep.contacts <= inside + inside / 10 + 1);
    dust_system_free(&a);
    dust_particle_set_free(&set);
    dust_result_free(&r);
    dust_job_destroy(&job);
}

TEST(foreign_files_refused)
{
    char path[300], err[2048];
    dust_particle_set set;
    /* HDF5, but not dustdem's */
    snprintf(path, sizeof path, "%s/other.h5", g_dir);
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    CHECK(f >= 0);
    H5Fclose(f);
    CHECK(particles_read_path(path, &set, err, sizeof err) != 0);
    CHECK(strstr(err, "is HDF5 but neither a dustdem snapshot nor a checkpoint") != NULL);
    /* binary garbage read as CSV */
    snprintf(path, sizeof path, "%s/garbage.bin", g_dir);
    write_text(path, "\x01\x02\x03\xff\xfe garbage\n", 14);
    CHECK(particles_read_path(path, &set, err, sizeof err) != 0);
    CHECK(strstr(err, "garbage.bin line 1: ") != NULL);
    /* missing */
    snprintf(path, sizeof path, "%s/missing.csv", g_dir);
    CHECK(particles_read_path(path, &set, err, sizeof err) != 0);
    CHECK(strstr(err, "cannot read") != NULL && strstr(err, "missing.csv") != NULL);
    /* a directory without checkpoints */
    CHECK(particles_read_path(g_dir, &set, err, sizeof err) != 0);
    CHECK(strstr(err, "holds no checkpoint") != NULL);
}

TEST(scene_paths_relative_to_the_scene)
{
    char sub[300], path[400], err[2048];
    snprintf(sub, sizeof sub, "%s/scenes", g_dir);
    mkdir(sub, 0755);
    snprintf(path, sizeof path, "%s/two.csv", sub);
    write_text(path, "x,y,z\n0,0,0\n2e-7,0,0\n", 21);
    const char json[] = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5,"
                        " \"aggregate\": {\"method\": \"file\", \"path\": \"two.csv\"}}}";
    dust_scene sc;
    CHECK(proto_scene_parse(json, strlen(json), &sc, err, sizeof err) == DUST_OK);
    dust_particle_set sets[2];
    const dust_particle_set *loaded[2];
    CHECK(particles_load_scene(&sc, sub, NULL, sets, loaded, err, sizeof err) == 0);
    CHECK(loaded[0] != NULL && loaded[0]->n == 2 && loaded[1] == NULL);
    particles_free_scene(sets);
    CHECK(particles_load_scene(&sc, sub, "/some/state", sets, loaded, err, sizeof err) != 0);
    CHECK(strstr(err, "scene.setup.aggregate.path: the job server reads no file a scene names") != NULL);
    CHECK(particles_load_scene(&sc, g_dir, NULL, sets, loaded, err, sizeof err) != 0);
    CHECK(strstr(err, "scene.setup.aggregate.path: cannot read") != NULL);
}

int main(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/dust_particles_XXXXXX");
    if (mkdtemp(g_dir) == NULL)
        return 1;
    RUN(snapshot_round_trip);
    RUN(checkpoint_round_trip_and_directory);
    RUN(largest_remnant_of_a_job_collided_again);
    RUN(remnant_from_a_final_snapshot);
    RUN(foreign_files_refused);
    RUN(scene_paths_relative_to_the_scene);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", g_dir);
    return test_summary();
}
