/*
 * test_slurm_cmd.c -- the Slurm executor's reading of Slurm, without a
 * cluster: the check of --slurm-sbatch-args (an allow-list of sbatch long
 * options written out in full: no getopt abbreviation, no bundle of short
 * options reaches an option the executor sets), the squeue listing (an id
 * listed with another job's comment is not ours) and scontrol's job record
 * (the comment, the user, the state of the first record); and the time
 * limit of --slurm-time auto: the rate measured on the server's finished
 * jobs (recorded wall seconds, particles and steps fed in, no timing) once
 * SLURM_CALIBRATE_MIN have finished, the fixed --slurm-rate before.
 */
#define _GNU_SOURCE

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "executor_ops.h"
#include "jobs.h"
#include "slurm_cmd.h"
#include "slurm_exec.h"
#include "testlib.h"

/* executor_slurm_check with only sbatch_args set: 0 accepted, -1 refused */
static int check_args(const char *args, char *err, size_t errlen)
{
    executor_config c;
    memset(&c, 0, sizeof c);
    snprintf(c.kind, sizeof c.kind, "slurm");
    snprintf(c.time, sizeof c.time, "auto");
    snprintf(c.sbatch_args, sizeof c.sbatch_args, "%s", args);
    err[0] = '\0';
    return executor_slurm_check(&c, err, errlen);
}

static int refused(const char *args)
{
    char err[512];
    int rc = check_args(args, err, sizeof err);
    if (rc == 0)
        fprintf(stderr, "  accepted: '%s'\n", args);
    else if (err[0] == '\0')
        fprintf(stderr, "  refused without a message: '%s'\n", args);
    return rc != 0 && err[0] != '\0';
}

static int accepted(const char *args)
{
    char err[512];
    int rc = check_args(args, err, sizeof err);
    if (rc != 0)
        fprintf(stderr, "  refused: '%s': %s\n", args, err);
    return rc == 0;
}

TEST(sbatch_args_usual_options_pass)
{
    CHECK(accepted(""));
    CHECK(accepted("--qos=normal --mem=8G"));
    CHECK(accepted("  --qos=long\t--mem-per-cpu=2000 --gres=gpu:1 --constraint=avx512&ib  "));
    CHECK(accepted("--exclusive --exclusive=user --nice --nice=10 --export=ALL,FOO=1 --mail-type=END,FAIL"));
    CHECK(accepted("--mail-user=a@b.c --reservation=r1 --exclude=node[01-04] --tmp=10G --hint=nomultithread"));
}

TEST(sbatch_args_owned_options_refused)
{
    static const char *const words[] = {
        "--partition=x", "--account=x", "--time=10", "--comment=x", "--chdir=/tmp", "--output=/tmp/o",
        "--error=/tmp/e", "--job-name=x", "--signal=B:USR1@1", "--requeue", "--no-requeue", "--array=0-3",
        "--wrap=true", "--cpus-per-task=4", "--ntasks=2", "--nodes=2", "--parsable", "--wait", "--input=/x",
        "--open-mode=truncate",
    };
    for (size_t i = 0; i < sizeof words / sizeof words[0]; i++)
        CHECK(refused(words[i]));
    char err[512];
    CHECK(check_args("--qos=normal --partition=x", err, sizeof err) != 0 && strstr(err, "--partition") != NULL);
}

/* issue 17, defect 9: getopt_long reads a unique prefix as the option it
 * abbreviates, and "-Qpzz" as -Q -p zz */
TEST(sbatch_args_abbreviations_and_bundles_refused)
{
    CHECK(refused("--parti=debug"));
    CHECK(refused("--chd=/tmp"));
    CHECK(refused("--no-req"));
    CHECK(refused("--comm=dustdem:x:y"));
    CHECK(refused("--sig=B:USR1@5"));
    CHECK(refused("--qos=normal --tim=5"));
    CHECK(refused("-Qpzz"));
    CHECK(refused("-Q"));
    CHECK(refused("-pdebug"));
    CHECK(refused("-J x"));
    CHECK(refused("-"));
    CHECK(refused("--"));
    CHECK(refused("--=x"));
    char err[512];
    CHECK(check_args("--parti=debug", err, sizeof err) != 0 && strstr(err, "--partition") != NULL);
    CHECK(check_args("-Qpzz", err, sizeof err) != 0 && strstr(err, "short options") != NULL);
}

TEST(sbatch_args_contract_breakers_refused)
{
    CHECK(refused("--clusters=other"));
    CHECK(refused("--test-only"));
    CHECK(refused("--help"));
    CHECK(refused("--usage"));
    CHECK(refused("--version"));
    CHECK(refused("--uid=0"));
    CHECK(refused("--hold"));
    CHECK(refused("--qos"));        /* would take the next word (the script) as its value */
    CHECK(refused("--mem="));       /* an empty value */
    CHECK(refused("--quiet=yes"));  /* takes none */
    CHECK(refused("--qo=normal"));  /* an abbreviation even of an allowed one */
    CHECK(refused("qos=normal"));
    CHECK(refused("--qos=a\x01"));
}

TEST(sbatch_args_split_words)
{
    char buf[] = " --qos=a  --mem=1G\t--exclusive ";
    const char *w[4];
    int n = -1;
    char err[256];
    CHECK(slurm_sbatch_args_split(buf, w, 4, &n, err, sizeof err) == 0);
    CHECK(n == 3);
    CHECK(n == 3 && strcmp(w[0], "--qos=a") == 0 && strcmp(w[1], "--mem=1G") == 0 && strcmp(w[2], "--exclusive") == 0);
    char buf2[] = "--quiet --quiet --quiet";
    CHECK(slurm_sbatch_args_split(buf2, w, 2, &n, err, sizeof err) != 0);
}

/* issue 17, defect 4: an id listed with another comment is not ours */
TEST(listing_foreign_comment_not_ours)
{
    char text[] = "101|RUNNING|node1|dustdem:abc123abc123:j-1|None\n"
                  "102|PENDING|n/a|somebody else's comment|Priority\n"
                  "103|COMPLETED+|node2|dustdem:abc123abc123:j-3|None\n"
                  "garbage line\n"
                  "x1|RUNNING|n|c|r\n"
                  "104|RUNNING|node1||None";
    slurm_listing L;
    char err[256];
    CHECK(slurm_listing_parse(text, &L, err, sizeof err) == 0);
    CHECK(L.n == 4);
    CHECK(slurm_listing_find_ours(&L, "101", "dustdem:abc123abc123:j-1") != NULL);
    CHECK(slurm_listing_find_ours(&L, "101", "dustdem:abc123abc123:j-2") == NULL);
    CHECK(slurm_listing_find_ours(&L, "102", "dustdem:abc123abc123:j-2") == NULL);
    CHECK(slurm_listing_find(&L, "102") != NULL);
    CHECK(slurm_listing_find_ours(&L, "104", "dustdem:abc123abc123:j-4") == NULL);
    CHECK(slurm_listing_find_ours(&L, "104", "") == NULL);
    CHECK(slurm_listing_find_ours(&L, "", "dustdem:abc123abc123:j-1") == NULL);
    const slurm_job_entry *e = slurm_listing_find_ours(&L, "103", "dustdem:abc123abc123:j-3");
    CHECK(e != NULL && strcmp(e->state, "COMPLETED") == 0 && slurm_state_terminal(e->state));
    CHECK(slurm_listing_find(&L, "105") == NULL);
    slurm_listing_free(&L);
    char blank[] = "";
    CHECK(slurm_listing_parse(blank, &L, err, sizeof err) == 0 && L.n == 0);
    slurm_listing_free(&L);
}

/* issue 17, defects 4 and 5: scontrol's record of a job, the confirmation
 * asked before a job missing from squeue is taken for gone */
TEST(show_parse_record)
{
    const char *text =
        "JobId=4711 JobName=dustdem-j-1\n"
        "   UserId=alice(1001) GroupId=alice(1001) MCS_label=N/A\n"
        "   Priority=1 Nice=0 Account=(null) QOS=normal\n"
        "   JobState=RUNNING Reason=None Dependency=(null)\n"
        "   Requeue=1 Restarts=2 BatchFlag=1 Reboot=0 ExitCode=0:0\n"
        "   BatchHost=node017\n"
        "   Comment=dustdem:abc123abc123:j-1 \n"
        "   StdOut=/x/slurm.out\n"
        "\n"
        "JobId=4712 JobName=other\n"
        "   JobState=COMPLETED Reason=None\n";
    slurm_job_detail d;
    slurm_show_parse(text, &d);
    CHECK(strcmp(d.id, "4711") == 0);
    CHECK(strcmp(d.state, "RUNNING") == 0);
    CHECK(strcmp(d.uid, "1001") == 0);
    CHECK(strcmp(d.comment, "dustdem:abc123abc123:j-1") == 0);
    CHECK(strcmp(d.host, "node017") == 0);
    CHECK(strcmp(d.exit_code, "0:0") == 0);
    CHECK(d.restarts == 2);

    /* a comment with blanks is read whole: it is not the token it starts with */
    slurm_show_parse("JobId=9 JobName=x\n   UserId=bob(7) JobState=PENDING Reason=Priority\n"
                     "   Comment=dustdem:abc123abc123:j-1 and more\n",
                     &d);
    CHECK(strcmp(d.comment, "dustdem:abc123abc123:j-1 and more") == 0);
    CHECK(strcmp(d.uid, "7") == 0 && strcmp(d.state, "PENDING") == 0 && strcmp(d.reason, "Priority") == 0);

    /* no comment line at all */
    slurm_show_parse("JobId=10 JobName=x\n   UserId=bob(7)\n   JobState=CANCELLED Reason=None ExitCode=0:15\n", &d);
    CHECK(d.comment[0] == '\0' && strcmp(d.state, "CANCELLED") == 0 && d.restarts == -1);
    slurm_show_parse("", &d);
    CHECK(d.id[0] == '\0' && d.state[0] == '\0');
}

static executor_config auto_cfg(void)
{
    executor_config c;
    memset(&c, 0, sizeof c);
    snprintf(c.time, sizeof c.time, "auto");
    c.time_max = 1440;
    c.cpus = 2;
    c.signal_margin = 300;
    c.rate = 3e6;
    return c;
}

/* the limit of "auto" from a given rate: ceil((1.5 work / rate + 2 margin + 300 s) / 60) */
static int expected_minutes(double work, double rate, double margin)
{
    return (int)ceil((1.5 * work / rate + 2.0 * margin + 300.0) / 60.0);
}

TEST(time_limit_auto_follows_measured_rate)
{
    executor_config c = auto_cfg();
    char why[160];
    double work = 2.0e5 * 1.0e6; /* 2e11 particle-steps */
    /* fewer than SLURM_CALIBRATE_MIN finished: the fixed rate x CPUs, said */
    int fixed = slurm_time_limit(&c, work, 1.0e7, SLURM_CALIBRATE_MIN - 1, why, sizeof why);
    CHECK(fixed == expected_minutes(work, 3e6 * 2, 300));
    CHECK(strstr(why, "fixed --slurm-rate") != NULL);
    /* enough: the measured rate of one job (not times the CPUs again) */
    int measured = slurm_time_limit(&c, work, 1.0e7, SLURM_CALIBRATE_MIN, why, sizeof why);
    CHECK(measured == expected_minutes(work, 1.0e7, 300));
    CHECK(strstr(why, "measured on 3 finished jobs") != NULL);
    CHECK(measured < fixed);
    int slow = slurm_time_limit(&c, work, 4.0e6, 10, why, sizeof why);
    CHECK(slow == expected_minutes(work, 4.0e6, 300) && slow > fixed);
    /* a NaN or zero measured rate counts as none */
    CHECK(slurm_time_limit(&c, work, NAN, 10, why, sizeof why) == fixed);
    CHECK(slurm_time_limit(&c, work, 0.0, 10, why, sizeof why) == fixed);
    /* bounded: never under SLURM_MIN_LIMIT_MIN, never over --slurm-time-max, unknown work gets the cap */
    c.signal_margin = 10;
    int least = slurm_time_limit(&c, 1.0, 1.0e9, 10, why, sizeof why);
    CHECK(least == expected_minutes(1.0, 1.0e9, 10) && least >= SLURM_MIN_LIMIT_MIN);
    c.signal_margin = 300;
    CHECK(slurm_time_limit(&c, 1e15, 1.0e3, 10, why, sizeof why) == 1440);
    CHECK(slurm_time_limit(&c, -1.0, 1.0e7, 10, why, sizeof why) == 1440);
    /* a fixed --slurm-time is taken as it is */
    snprintf(c.time, sizeof c.time, "90");
    CHECK(slurm_time_limit(&c, work, 1.0e7, 10, why, sizeof why) == 90);
}

/* a job of the table done with recorded particles, steps and wall seconds */
static job *done_job(jobs *js, const char *id, int64_t n, int64_t steps, double wall)
{
    dust_scene sc;
    memset(&sc, 0, sizeof sc);
    job *j = jobs_add(js, id, &sc, NULL, NULL);
    if (j == NULL)
        return NULL;
    j->st.state = PROTO_STATE_DONE;
    j->st.n_particles = n;
    j->st.step = steps;
    j->st.max_steps = 2 * steps;
    j->st.wall_seconds = wall;
    return j;
}

TEST(measured_rate_from_finished_jobs)
{
    char dir[] = "/tmp/dustdem-test-rate-XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    jobs js;
    char err[256];
    CHECK(jobs_init(&js, dir, err, sizeof err) == 0);
    size_t n = 99;
    CHECK(isnan(jobs_measured_rate(&js, &n)) && n == 0);
    /* 1e4 x 1e4 in 10 s and 2e4 x 1e4 in 30 s: 3e8 particle-steps in 40 s */
    CHECK(done_job(&js, "a", 10000, 10000, 10.0) != NULL);
    CHECK(done_job(&js, "b", 20000, 10000, 30.0) != NULL);
    job *q = done_job(&js, "c", 50000, 10000, 1.0);
    CHECK(q != NULL);
    q->st.state = PROTO_STATE_RUNNING; /* not finished: does not count */
    job *f = done_job(&js, "d", 50000, 10000, 1.0);
    CHECK(f != NULL);
    f->st.state = PROTO_STATE_FAILED;
    double r = jobs_measured_rate(&js, &n);
    CHECK(n == 2 && fabs(r - 3e8 / 40.0) < 1e-6 * r);
    /* two jobs: still the fixed rate; a third at the same rate: the measured one */
    executor_config c = auto_cfg();
    char why[160];
    double work = 1e11;
    CHECK(slurm_time_limit(&c, work, r, n, why, sizeof why) == expected_minutes(work, 6e6, 300));
    CHECK(done_job(&js, "e", 30000, 10000, 40.0) != NULL); /* 3e8 in 40 s as well */
    r = jobs_measured_rate(&js, &n);
    CHECK(n == 3 && fabs(r - 7.5e6) < 1e-6 * r);
    CHECK(slurm_time_limit(&c, work, r, n, why, sizeof why) == expected_minutes(work, 7.5e6, 300));
    jobs_free(&js);
    char jobs_dir[sizeof dir + 8];
    snprintf(jobs_dir, sizeof jobs_dir, "%s/jobs", dir);
    rmdir(jobs_dir);
    rmdir(dir);
}

int main(void)
{
    RUN(sbatch_args_usual_options_pass);
    RUN(sbatch_args_owned_options_refused);
    RUN(sbatch_args_abbreviations_and_bundles_refused);
    RUN(sbatch_args_contract_breakers_refused);
    RUN(sbatch_args_split_words);
    RUN(listing_foreign_comment_not_ours);
    RUN(show_parse_record);
    RUN(time_limit_auto_follows_measured_rate);
    RUN(measured_rate_from_finished_jobs);
    return test_summary();
}
