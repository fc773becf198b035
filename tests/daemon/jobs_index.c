/*
 * jobs_index.c -- the job table's index by id (daemon/serve/jobs.h): look-ups
 * after inserts, single removals and batch removals (jobs_remove_marked,
 * which also rebuilds the index), the same ids inserted again, the table's
 * submission order kept throughout.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../testlib.h"
#include "jobs.h"

#define N 20000

static char state_dir[64];

static void id_of(size_t i, char *out, size_t cap)
{
    snprintf(out, cap, "job-%05zu", i);
}

static job *add(jobs *js, size_t i)
{
    char id[32];
    id_of(i, id, sizeof id);
    dust_scene sc;
    memset(&sc, 0, sizeof sc);
    char *text = strdup("{}");
    job *j = jobs_add(js, id, &sc, text, NULL);
    if (j == NULL)
        free(text);
    return j;
}

static bool order_ok(const jobs *js)
{
    for (size_t i = 1; i < js->n; i++)
        if (strcmp(js->v[i - 1]->st.job, js->v[i]->st.job) >= 0)
            return false;
    return true;
}

TEST(insert_find)
{
    jobs js;
    char err[256];
    CHECK(jobs_init(&js, state_dir, err, sizeof err) == 0);
    CHECK(jobs_find(&js, "job-00000") == NULL); /* an empty table */
    for (size_t i = 0; i < N; i++)
        CHECK(add(&js, i) != NULL);
    CHECK(js.n == N);
    size_t found = 0;
    for (size_t i = 0; i < N; i++) {
        char id[32];
        id_of(i, id, sizeof id);
        job *j = jobs_find(&js, id);
        found += j != NULL && strcmp(j->st.job, id) == 0;
    }
    CHECK(found == N);
    CHECK(jobs_find(&js, "job-99999") == NULL);
    CHECK(jobs_find(&js, "") == NULL);
    CHECK(jobs_find(&js, "job-0000") == NULL); /* a prefix of ids */
    CHECK(add(&js, 7) == NULL);                /* an id in the table already is refused */
    CHECK(js.n == N);
    CHECK(order_ok(&js));
    jobs_free(&js);
}

TEST(remove_one_and_marked)
{
    jobs js;
    char err[256];
    CHECK(jobs_init(&js, state_dir, err, sizeof err) == 0);
    for (size_t i = 0; i < N; i++)
        add(&js, i);
    jobs_remove(&js, jobs_find(&js, "job-00010"));
    CHECK(jobs_find(&js, "job-00010") == NULL);
    CHECK(jobs_find(&js, "job-00011") != NULL);
    CHECK(js.n == N - 1);
    /* every job but each tenth (job-00010 is gone already), in one pass */
    for (size_t i = 0; i < js.n; i++)
        js.v[i]->doomed = atoi(js.v[i]->st.job + 4) % 10 != 0;
    size_t removed = jobs_remove_marked(&js);
    CHECK(removed == N - N / 10);
    CHECK(js.n == N / 10 - 1);
    CHECK(order_ok(&js));
    size_t ok = 0;
    for (size_t i = 0; i < N; i++) {
        char id[32];
        id_of(i, id, sizeof id);
        job *j = jobs_find(&js, id);
        ok += (i % 10 == 0 && i != 10) == (j != NULL);
    }
    CHECK(ok == N);
    /* the removed ids come back as new jobs, found, at the end of the table */
    for (size_t i = 1; i < 100; i++)
        if (i % 10 != 0)
            CHECK(add(&js, i) != NULL);
    CHECK(jobs_find(&js, "job-00055") != NULL);
    CHECK(strcmp(js.v[js.n - 1]->st.job, "job-00099") == 0);
    CHECK(js.n == N / 10 - 1 + 90);
    jobs_free(&js);
}

TEST(churn_stays_correct)
{
    /* a submit/cancel/purge loop: one in, one out, many rounds; the index must keep finding the live ones */
    jobs js;
    char err[256];
    CHECK(jobs_init(&js, state_dir, err, sizeof err) == 0);
    size_t bad = 0;
    for (size_t i = 0; i < 50000; i++) {
        add(&js, i);
        if (i >= 100) {
            char id[32];
            id_of(i - 100, id, sizeof id);
            job *j = jobs_find(&js, id);
            bad += j == NULL;
            if (j != NULL) {
                j->doomed = true;
                jobs_remove_marked(&js);
            }
        }
        char live[32];
        id_of(i, live, sizeof live);
        bad += jobs_find(&js, live) == NULL;
    }
    CHECK(bad == 0);
    CHECK(js.n == 100);
    CHECK(js.idx_cap <= 1024); /* removed entries do not grow the index for ever */
    jobs_free(&js);
}

int main(void)
{
    snprintf(state_dir, sizeof state_dir, "/tmp/dustdem-jobs-index.%ld", (long)getpid());
    RUN(insert_find);
    RUN(remove_one_and_marked);
    RUN(churn_stays_correct);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", state_dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", state_dir);
    return test_summary();
}
