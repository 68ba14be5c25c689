/* Replays an FMU's shared library, FMI 2.0 or 3.0 Co-Simulation, on a plan written by
 * tests/test_cross_platform.py, for the cross-built binaries: compiled with mingw-w64 and run
 * under wine for win64, with aarch64-linux-gnu-gcc and run under qemu-user for aarch64-linux.
 *
 *   replay LIBRARY PLAN        results on stdout, the FMU's log on stderr
 *
 * PLAN, one item per line: "fmi 2|3", "token T", "resource R" (the rest of the line: a URI for
 * FMI 2.0, a path for 3.0), "start N" then N lines "TYPE VR VALUE", "inputs N" / "outputs N"
 * then N lines "TYPE VR COUNT" (COUNT elements from VR: an FMI 3.0 array or FMI 2.0 scalars
 * with consecutive references), "steps N H" then N+1 lines of input values, "state_at K",
 * and optionally "fail N H" then N start values of a second instance (its inputs left at their
 * start values) whose first step, of size H, must fail.
 * TYPE is r (real/Float64), i (integer/Int32) or b (boolean); reals travel as the 16 hex digits
 * of their IEEE-754 bits, so that no printf or strtod of any C library rounds them.
 *
 * Output: "version V", "row K v..." (the outputs at t_K = K*H, before the inputs of row K are
 * set, as python/dlpm_cosim/reference.py replays), "restore K equal|differ N" (the run from an
 * FMU state saved at t_K against the first run), "faillog ..." (the message of the failing step),
 * "fail S1 S2" (status of the failing step and of a step after it), "lastlog ..." (the message
 * refusing the second) and "done". Any unexpected status: "error ..." and exit 1. */
#define __USE_MINGW_ANSI_STDIO 1
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _WIN32
#include <windows.h>
static void *lib_open(const char *p) { return (void *)LoadLibraryA(p); }
static void *lib_sym(void *h, const char *n) { return (void *)GetProcAddress((HMODULE)h, n); }
#else
#include <dlfcn.h>
static void *lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(void *h, const char *n) { return dlsym(h, n); }
#endif

enum { MAXV = 512 };
typedef struct { char type; uint32_t vr; uint32_t count; } Entry;
typedef struct { char type; uint32_t vr; char value[40]; } Start;

static int fmi;
static char token[256], resource[65536], lastlog[2048];
static Start starts[64], fails[64];
static int nstart, nfail = -1, nin, nout, nsteps, state_at = -1;
static Entry ins[MAXV], outs[MAXV];
static double h, fail_h;
static char **rows; /* nsteps+1 lines of input values */
static void *lib;

static void die(const char *what) { printf("error %s\n", what); fflush(stdout); exit(1); }
static void *sym(const char *n) {
    void *p = lib_sym(lib, n);
    if (!p) { printf("error missing symbol %s\n", n); exit(1); }
    return p;
}
static double from_hex(const char *s) {
    uint64_t b = strtoull(s, NULL, 16); double d; memcpy(&d, &b, 8); return d;
}
static uint64_t bits(double d) { uint64_t b; memcpy(&b, &d, 8); return b; }

/* ---- FMI 2.0 ---- */
typedef void *C2;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t); void (*free)(void *); void *step_finished; void *env;
} Cb2;
static void on_log2(void *env, const char *name, int status, const char *cat, const char *msg, ...) {
    (void)env; (void)name;
    va_list ap; va_start(ap, msg);
    vsnprintf(lastlog, sizeof lastlog, msg, ap); va_end(ap);
    fprintf(stderr, "[%d %s] %s\n", status, cat, lastlog);
}
/* ---- FMI 3.0 ---- */
static void on_log3(void *env, int status, const char *cat, const char *msg) {
    (void)env;
    snprintf(lastlog, sizeof lastlog, "%s", msg);
    fprintf(stderr, "[%d %s] %s\n", status, cat, msg);
}

typedef int (*SetR)(void *, const uint32_t *, size_t, const double *, size_t);
typedef int (*SetI)(void *, const uint32_t *, size_t, const int32_t *, size_t);
typedef int (*SetB3)(void *, const uint32_t *, size_t, const bool *, size_t);
typedef int (*Set2)(void *, const uint32_t *, size_t, const void *);

/* Sets COUNT values of one entry from strings (FMI 2.0: COUNT scalars with consecutive refs). */
static int set_values(void *c, char type, uint32_t vr, uint32_t count, char **vals) {
    double r[MAXV]; int32_t iv[MAXV]; bool bv[MAXV]; uint32_t vrs[MAXV];
    for (uint32_t k = 0; k < count; k++) {
        vrs[k] = vr + k;
        if (type == 'r') r[k] = from_hex(vals[k]);
        else { iv[k] = (int32_t)strtol(vals[k], NULL, 10); bv[k] = iv[k] != 0; }
    }
    if (fmi == 2) {
        const char *n = type == 'r' ? "fmi2SetReal" : type == 'i' ? "fmi2SetInteger" : "fmi2SetBoolean";
        return ((Set2)sym(n))(c, vrs, count, type == 'r' ? (void *)r : (void *)iv);
    }
    if (type == 'r') return ((SetR)sym("fmi3SetFloat64"))(c, &vr, 1, r, count);
    if (type == 'i') return ((SetI)sym("fmi3SetInt32"))(c, &vr, 1, iv, count);
    return ((SetB3)sym("fmi3SetBoolean"))(c, &vr, 1, bv, count);
}

/* All outputs as text ("hex-or-int ..."), into buf. */
static int get_outputs(void *c, char *buf, size_t cap) {
    size_t at = 0;
    buf[0] = 0;
    for (int e = 0; e < nout; e++) {
        double r[MAXV]; int32_t iv[MAXV]; bool bv[MAXV]; uint32_t vrs[MAXV];
        uint32_t n = outs[e].count, vr = outs[e].vr; char t = outs[e].type; int s;
        for (uint32_t k = 0; k < n; k++) vrs[k] = vr + k;
        if (fmi == 2) {
            const char *f = t == 'r' ? "fmi2GetReal" : t == 'i' ? "fmi2GetInteger" : "fmi2GetBoolean";
            s = ((Set2)sym(f))(c, vrs, n, t == 'r' ? (void *)r : (void *)iv);
        } else if (t == 'r') s = ((SetR)sym("fmi3GetFloat64"))(c, &vr, 1, r, n);
        else if (t == 'i') s = ((SetI)sym("fmi3GetInt32"))(c, &vr, 1, iv, n);
        else { s = ((SetB3)sym("fmi3GetBoolean"))(c, &vr, 1, bv, n); for (uint32_t k = 0; k < n; k++) iv[k] = bv[k]; }
        if (s != 0) return s;
        for (uint32_t k = 0; k < n; k++) {
            if (t == 'r') at += snprintf(buf + at, cap - at, " %016" PRIx64, bits(r[k]));
            else at += snprintf(buf + at, cap - at, " %d", (int)iv[k]);
        }
    }
    return 0;
}

static void *instantiate(void) {
    if (fmi == 2) {
        static Cb2 cb = {on_log2, calloc, free, NULL, NULL};
        typedef C2 (*F)(const char *, int, const char *, const char *, const Cb2 *, int, int);
        return ((F)sym("fmi2Instantiate"))("replay", 1, token, resource, &cb, 0, 0);
    }
    typedef void *(*F)(const char *, const char *, const char *, bool, bool, bool, bool,
                       const uint32_t *, size_t, void *, void *, void *);
    return ((F)sym("fmi3InstantiateCoSimulation"))("replay", token, resource, false, false, false,
                                                   false, NULL, 0, NULL, (void *)on_log3, NULL);
}

/* Start values, then initialisation with the inputs of row 0 set in it. */
static int init(void *c, Start *sv, int n, double stop) {
    typedef int (*Setup2)(void *, int, double, double, int, double);
    typedef int (*Enter3)(void *, bool, double, double, bool, double);
    typedef int (*One)(void *);
    if (fmi == 2 && ((Setup2)sym("fmi2SetupExperiment"))(c, 0, 0.0, 0.0, 1, stop)) return 1;
    for (int k = 0; k < n; k++) {
        char *v = sv[k].value;
        if (set_values(c, sv[k].type, sv[k].vr, 1, &v)) return 2;
    }
    int s = fmi == 2 ? ((One)sym("fmi2EnterInitializationMode"))(c)
                     : ((Enter3)sym("fmi3EnterInitializationMode"))(c, false, 0.0, 0.0, true, stop);
    return s ? 3 : 0;
}

static int step(void *c, double t, double dt) {
    if (fmi == 2) {
        typedef int (*F)(void *, double, double, int);
        return ((F)sym("fmi2DoStep"))(c, t, dt, 0);
    }
    typedef int (*F)(void *, double, double, bool, bool *, bool *, bool *, double *);
    bool a, b, e; double last;
    return ((F)sym("fmi3DoStep"))(c, t, dt, false, &a, &b, &e, &last);
}

/* Splits the input row of step k into values and sets them. */
static int set_row(void *c, int k) {
    static char line[65536]; char *vals[MAXV]; int n = 0;
    snprintf(line, sizeof line, "%s", rows[k]);
    for (char *p = strtok(line, " \n"); p && n < MAXV; p = strtok(NULL, " \n")) vals[n++] = p;
    int at = 0;
    for (int e = 0; e < nin; e++) {
        if (at + (int)ins[e].count > n) return 1;
        if (set_values(c, ins[e].type, ins[e].vr, ins[e].count, vals + at)) return 2;
        at += ins[e].count;
    }
    return 0;
}

static int fmu_state(void *c, void **st, const char *op) {
    typedef int (*G)(void *, void **);
    typedef int (*S)(void *, void *);
    const char *pre = fmi == 2 ? "fmi2" : "fmi3", *suf = fmi == 2 ? "FMUstate" : "FMUState";
    char n[64]; snprintf(n, sizeof n, "%s%s%s", pre, op, suf);
    if (!strcmp(op, "Set")) return ((S)sym(n))(c, *st);
    return ((G)sym(n))(c, st);
}

static char *read_line(FILE *f) {
    static char buf[65536];
    if (!fgets(buf, sizeof buf, f)) die("plan ends early");
    buf[strcspn(buf, "\r\n")] = 0;
    return buf;
}

static void read_plan(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) die("cannot open plan");
    char key[32]; int n;
    while (fscanf(f, "%31s", key) == 1) {
        if (!strcmp(key, "fmi")) { if (fscanf(f, "%d", &fmi) != 1) die("fmi"); }
        else if (!strcmp(key, "token")) { if (fscanf(f, "%255s", token) != 1) die("token"); }
        else if (!strcmp(key, "resource")) { fgetc(f); snprintf(resource, sizeof resource, "%s", read_line(f)); }
        else if (!strcmp(key, "start") || !strcmp(key, "fail")) {
            Start *s = key[0] == 's' ? starts : fails;
            if (fscanf(f, "%d", &n) != 1 || n > 64) die("start count");
            if (key[0] == 'f') {
                char hx[40];
                if (fscanf(f, "%39s", hx) != 1) die("fail step size");
                fail_h = from_hex(hx);
            }
            for (int k = 0; k < n; k++)
                if (fscanf(f, " %c %" SCNu32 " %39s", &s[k].type, &s[k].vr, s[k].value) != 3) die("start value");
            if (key[0] == 's') nstart = n; else nfail = n;
        } else if (!strcmp(key, "inputs") || !strcmp(key, "outputs")) {
            Entry *e = key[0] == 'i' ? ins : outs;
            if (fscanf(f, "%d", &n) != 1 || n > MAXV) die("entry count");
            for (int k = 0; k < n; k++)
                if (fscanf(f, " %c %" SCNu32 " %" SCNu32, &e[k].type, &e[k].vr, &e[k].count) != 3 || e[k].count > MAXV) die("entry");
            if (key[0] == 'i') nin = n; else nout = n;
        } else if (!strcmp(key, "steps")) {
            char hx[40];
            if (fscanf(f, "%d %39s", &nsteps, hx) != 2) die("steps");
            h = from_hex(hx);
            fgetc(f);
            rows = calloc(nsteps + 1, sizeof *rows);
            for (int k = 0; k <= nsteps; k++) rows[k] = strdup(read_line(f));
        } else if (!strcmp(key, "state_at")) { if (fscanf(f, "%d", &state_at) != 1) die("state_at"); }
        else die(key);
    }
    fclose(f);
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: replay LIBRARY PLAN\n"); return 2; }
    read_plan(argv[2]);
    lib = lib_open(argv[1]);
    if (!lib) die("cannot load the library");
    typedef const char *(*V)(void);
    typedef int (*One)(void *);
    typedef void (*Free)(void *);
    printf("version %s\n", ((V)sym(fmi == 2 ? "fmi2GetVersion" : "fmi3GetVersion"))());
    void *c = instantiate();
    if (!c) die("instantiate");
    double stop = nsteps * h;
    if (init(c, starts, nstart, stop)) die("initialisation");
    if (set_row(c, 0)) die("inputs of row 0");
    if (((One)sym(fmi == 2 ? "fmi2ExitInitializationMode" : "fmi3ExitInitializationMode"))(c)) die("exit initialisation");
    static char out[65536];
    char **first = calloc(nsteps + 1, sizeof *first);
    void *st = NULL;
    for (int k = 0; k <= nsteps; k++) {
        if (k == state_at && fmu_state(c, &st, "Get")) die("get FMU state");
        if (get_outputs(c, out, sizeof out)) die("get outputs");
        first[k] = strdup(out);
        printf("row %d%s\n", k, out);
        if (k == nsteps) break;
        if (set_row(c, k)) die("set inputs");
        if (step(c, k * h, h)) die("doStep");
    }
    if (state_at >= 0) {
        /* Back to t_K from the end of the run, and the same steps again: the same outputs. */
        if (fmu_state(c, &st, "Set")) die("set FMU state");
        int differ = 0;
        for (int k = state_at; k <= nsteps; k++) {
            if (get_outputs(c, out, sizeof out)) die("get outputs after restore");
            differ += strcmp(out, first[k]) != 0;
            if (k == nsteps) break;
            if (set_row(c, k) || step(c, k * h, h)) die("step after restore");
        }
        printf("restore %d %s %d\n", state_at, differ ? "differ" : "equal", differ);
        if (fmu_state(c, &st, "Free")) die("free FMU state");
    }
    if (((One)sym(fmi == 2 ? "fmi2Terminate" : "fmi3Terminate"))(c)) die("terminate");
    ((Free)sym(fmi == 2 ? "fmi2FreeInstance" : "fmi3FreeInstance"))(c);
    if (nfail >= 0) {
        void *d = instantiate();
        if (!d) die("instantiate the failing instance");
        if (init(d, fails, nfail, stop) ||
            ((One)sym(fmi == 2 ? "fmi2ExitInitializationMode" : "fmi3ExitInitializationMode"))(d))
            die("initialise the failing instance");
        int s1 = step(d, 0.0, fail_h);
        printf("faillog %s\n", lastlog);
        int s2 = step(d, 0.0, fail_h);
        printf("fail %d %d\n", s1, s2);
        printf("lastlog %s\n", lastlog);
        ((Free)sym(fmi == 2 ? "fmi2FreeInstance" : "fmi3FreeInstance"))(d);
    }
    printf("done\n");
    return 0;
}
