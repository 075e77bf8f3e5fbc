/* Runs the tape interpreter of lti_param.c on a program file: u64 sz_w, ninstr, np, nout, the
   instruction records, then npoints x np input values; prints every output in C99 hex (%a). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "lti_param.h"

int main(int argc, char **argv) {
    FILE *fp;
    unsigned long long head[4];
    ltip_tape t;
    double *p;
    long i, k, npts;
    if (argc < 3 || !(fp = fopen(argv[1], "rb"))) return 2;
    npts = atol(argv[2]);
    if (fread(head, 8, 4, fp) != 4) return 2;
    memset(&t, 0, sizeof t);
    t.sz_w = (size_t)head[0]; t.ninstr = (size_t)head[1]; t.np = (size_t)head[2]; t.nout = (size_t)head[3];
    t.code = (ltip_instr *)calloc(t.ninstr + 1, sizeof(ltip_instr));
    t.w = (double *)calloc(t.sz_w + 1, sizeof(double));
    t.out = (double *)calloc(t.nout + 1, sizeof(double));
    p = (double *)calloc(t.np + 1, sizeof(double));
    if (fread(t.code, sizeof(ltip_instr), t.ninstr, fp) != t.ninstr) return 2;
    for (k = 0; k < npts; k++) {
        if (fread(p, 8, t.np, fp) != t.np) return 2;
        ltip_eval(&t, p);
        for (i = 0; i < (long)t.nout; i++) printf("%a\n", t.out[i]);
    }
    fclose(fp);
    free(t.code); free(t.w); free(t.out); free(p);
    return 0;
}
