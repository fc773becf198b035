# tests/search: libdustsearch (search/search.h), pure library, seconds.
# The posterior against a brute-force sum written in the test.
dust_add_test(search_posterior test_posterior.c LABELS "unit;fast" LIBS dustsearch TIMEOUT 120)
# The slot rule and the chooser's determinism (finish orders, resume).
dust_add_test(search_plan test_plan.c LABELS "unit;fast" LIBS dustsearch TIMEOUT 300)
# Bad specs refused naming the field, by every entry point.
dust_add_test(search_spec test_spec.c LABELS "unit;fast" LIBS dustsearch TIMEOUT 120)
