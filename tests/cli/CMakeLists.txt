# tests/cli -- libdustcli (cli/): the option-table parser and number formatting.
dust_add_test(cli_opts test_cli.c LABELS "fast;unit" LIBS dustcli)
