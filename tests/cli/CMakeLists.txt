# tests/cli -- libdustcli (cli/): the option-table parser and number formatting.
dust_add_test(test_cli test_cli.c LABELS fast unit LIBS dustcli)
