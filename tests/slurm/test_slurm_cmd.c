/*
 * test_slurm_cmd.c -- the Slurm executor's reading of Slurm, without a
 * cluster: the check of --slurm-sbatch-args (an allow-list of sbatch long
 * options written out in full: no getopt abbreviation, no bundle of short
 * options reaches an option the executor sets), the squeue listing (an id
 * listed with another job's comment is not ours) and scontrol's job record
 * (the comment, the user, the state of the first record).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "executor_ops.h"
#include "slurm_cmd.h"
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

int main(void)
{
    RUN(sbatch_args_usual_options_pass);
    RUN(sbatch_args_owned_options_refused);
    RUN(sbatch_args_abbreviations_and_bundles_refused);
    RUN(sbatch_args_contract_breakers_refused);
    RUN(sbatch_args_split_words);
    RUN(listing_foreign_comment_not_ours);
    RUN(show_parse_record);
    return test_summary();
}
