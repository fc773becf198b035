/*
 * number.c -- numbers for people, of libdustcli (dustcli.h): thousands
 * separators.
 */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "dustcli.h"

char *cli_thousands(char *buf, size_t cap, int64_t v)
{
    char digits[32], tmp[48];
    uint64_t u = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
    snprintf(digits, sizeof digits, "%" PRIu64, u);
    size_t nd = strlen(digits), o = 0;
    if (v < 0)
        tmp[o++] = '-';
    for (size_t i = 0; i < nd; i++) {
        if (i > 0 && (nd - i) % 3 == 0)
            tmp[o++] = ',';
        tmp[o++] = digits[i];
    }
    tmp[o] = '\0';
    snprintf(buf, cap, "%s", tmp);
    return buf;
}
