/*
 * test_fragments.c -- connected components of hand-made contact graphs
 * (docs/model.md §16), the coordination number (§14.6) and the outcome
 * classification of §16.
 *
 * Proves: labels are numbered by decreasing size with ties broken by the
 * smallest particle index; sizes descend; isolated particles are fragments
 * of size 1; duplicate edges and self-loops change nothing; bad indices are
 * refused; a random graph agrees with a reference breadth-first search.
 */
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "job/outcome.h"
#include "testlib.h"

TEST(empty_and_isolated)
{
    dust_fragments f;
    CHECK(dust_fragments_compute(0, NULL, 0, &f) == DUST_OK);
    CHECK(f.n_fragments == 0);
    dust_fragments_free(&f);

    CHECK(dust_fragments_compute(5, NULL, 0, &f) == DUST_OK);
    CHECK(f.n_fragments == 5);
    for (int i = 0; i < 5; i++) {
        CHECK(f.sizes[i] == 1);
        CHECK(f.label[i] == i);
    }
    dust_fragments_free(&f);
    CHECK(f.sizes == NULL && f.label == NULL && f.n_fragments == 0);
    dust_fragments_free(&f); /* twice is harmless */
}

TEST(chains_and_order)
{
    /* {0,1,2} {3,4} {5} {6} */
    const int32_t pairs[] = {1, 2, 0, 1, 3, 4};
    dust_fragments f;
    CHECK(dust_fragments_compute(7, pairs, 3, &f) == DUST_OK);
    CHECK(f.n_fragments == 4);
    const size_t sizes[] = {3, 2, 1, 1};
    const int32_t labels[] = {0, 0, 0, 1, 1, 2, 3};
    for (int c = 0; c < 4; c++)
        CHECK(f.sizes[c] == sizes[c]);
    for (int i = 0; i < 7; i++)
        CHECK(f.label[i] == labels[i]);
    dust_fragments_free(&f);
}

TEST(ties_by_smallest_index)
{
    /* {4,5} and {0,3} both of size 2: {0,3} first; then {1}, {2}; the larger
     * {6,7,8} (edges given out of order, j < i) comes before all of them */
    const int32_t pairs[] = {5, 4, 3, 0, 8, 7, 6, 8};
    dust_fragments f;
    CHECK(dust_fragments_compute(9, pairs, 4, &f) == DUST_OK);
    CHECK(f.n_fragments == 5);
    const size_t sizes[] = {3, 2, 2, 1, 1};
    const int32_t labels[] = {1, 3, 4, 1, 2, 2, 0, 0, 0};
    for (int c = 0; c < 5; c++)
        CHECK(f.sizes[c] == sizes[c]);
    for (int i = 0; i < 9; i++)
        CHECK(f.label[i] == labels[i]);
    dust_fragments_free(&f);
}

TEST(duplicates_and_self_loops)
{
    const int32_t pairs[] = {0, 1, 1, 0, 0, 1, 2, 2, 3, 3, 1, 3};
    dust_fragments f;
    CHECK(dust_fragments_compute(4, pairs, 6, &f) == DUST_OK);
    CHECK(f.n_fragments == 2);
    CHECK(f.sizes[0] == 3 && f.sizes[1] == 1);
    CHECK(f.label[0] == 0 && f.label[1] == 0 && f.label[3] == 0 && f.label[2] == 1);
    dust_fragments_free(&f);
}

TEST(bad_input)
{
    dust_fragments f;
    const int32_t bad1[] = {0, 4};
    CHECK(dust_fragments_compute(4, bad1, 1, &f) == DUST_EINVAL);
    CHECK(f.n_fragments == 0 && f.sizes == NULL && f.label == NULL);
    const int32_t bad2[] = {-1, 2};
    CHECK(dust_fragments_compute(4, bad2, 1, &f) == DUST_EINVAL);
    CHECK(dust_fragments_compute(4, NULL, 2, &f) == DUST_EINVAL);
    CHECK(dust_fragments_compute(4, NULL, 0, NULL) == DUST_EINVAL);
}

/* Reference: BFS labelling in order of the smallest index, then the same
 * ordering rule applied by brute force. */
TEST(random_graph_against_bfs)
{
    enum { N = 3000, E = 2600 };
    static int32_t pairs[2 * E];
    static int32_t comp[N], queue[N];
    static size_t csize[N];
    static int adjn[N], adj[N][16];
    uint64_t x = 12345;
    size_t ne = 0;
    memset(adjn, 0, sizeof adjn);
    for (int e = 0; e < E; e++) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        int a = (int)((x >> 33) % N);
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        int b = (int)((x >> 33) % N);
        if (adjn[a] >= 16 || adjn[b] >= 16)
            continue;
        pairs[2 * ne] = a;
        pairs[2 * ne + 1] = b;
        ne++;
        adj[a][adjn[a]++] = b;
        adj[b][adjn[b]++] = a;
    }
    int nc = 0;
    for (int i = 0; i < N; i++)
        comp[i] = -1;
    for (int i = 0; i < N; i++) {
        if (comp[i] >= 0)
            continue;
        int h = 0, t = 0;
        queue[t++] = i;
        comp[i] = nc;
        csize[nc] = 0;
        while (h < t) {
            int u = queue[h++];
            csize[nc]++;
            for (int k = 0; k < adjn[u]; k++)
                if (comp[adj[u][k]] < 0) {
                    comp[adj[u][k]] = nc;
                    queue[t++] = adj[u][k];
                }
        }
        nc++;
    }
    dust_fragments f;
    CHECK(dust_fragments_compute(N, pairs, ne, &f) == DUST_OK);
    CHECK(f.n_fragments == (size_t)nc);
    /* expected rank of a BFS component c (numbered by smallest index): the
     * number of components that are larger, or as large with a smaller number */
    int ok = 1;
    for (int i = 0; i < N; i++) {
        int c = comp[i];
        size_t rank = 0;
        for (int d = 0; d < nc; d++)
            if (csize[d] > csize[c] || (csize[d] == csize[c] && d < c))
                rank++;
        if (f.label[i] != (int32_t)rank || f.sizes[rank] != csize[c])
            ok = 0;
        if (i > 0 && i < nc && f.sizes[i] > f.sizes[i - 1])
            ok = 0;
    }
    CHECK(ok);
    dust_fragments_free(&f);
}

TEST(coordination_number)
{
    CHECK(dust_coordination(0, 0) == 0.0);
    CHECK(dust_coordination(10, 30) == 6.0);
    CHECK(dust_coordination(3, 1) == 2.0 / 3.0);
}

TEST(classification)
{
    /* N_tar = N_pro = 100: sticking for N_lar > 150, fragmentation below 100 */
    CHECK(dust_outcome_classify(200, 100, 100) == DUST_OUTCOME_STICKING);
    CHECK(dust_outcome_classify(151, 100, 100) == DUST_OUTCOME_STICKING);
    CHECK(dust_outcome_classify(150, 100, 100) == DUST_OUTCOME_BOUNCING);
    CHECK(dust_outcome_classify(100, 100, 100) == DUST_OUTCOME_BOUNCING);
    CHECK(dust_outcome_classify(99, 100, 100) == DUST_OUTCOME_FRAGMENTATION);
    /* pair: 2 = stuck, 1 = bounce */
    CHECK(dust_outcome_classify(2, 1, 1) == DUST_OUTCOME_STICKING);
    CHECK(dust_outcome_classify(1, 1, 1) == DUST_OUTCOME_BOUNCING);
    CHECK(strcmp(dust_outcome_name(DUST_OUTCOME_STICKING), "sticking") == 0);
    CHECK(strcmp(dust_outcome_name(DUST_OUTCOME_BOUNCING), "bouncing") == 0);
    CHECK(strcmp(dust_outcome_name(DUST_OUTCOME_FRAGMENTATION), "fragmentation") == 0);
    CHECK(strcmp(dust_stop_reason_name(DUST_STOP_NONE), "running") == 0);
    CHECK(strcmp(dust_stop_reason_name(DUST_STOP_DECIDED), "decided") == 0);
    CHECK(strcmp(dust_stop_reason_name(DUST_STOP_MAX_TIME), "max_time") == 0);
}

int main(void)
{
    RUN(empty_and_isolated);
    RUN(chains_and_order);
    RUN(ties_by_smallest_index);
    RUN(duplicates_and_self_loops);
    RUN(bad_input);
    RUN(random_graph_against_bfs);
    RUN(coordination_number);
    RUN(classification);
    return test_summary();
}
