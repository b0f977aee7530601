/* A small FMI 2.0 master in C for the hardening tests (memory, threads).
 *
 *   fmu_driver session SO GUID IN_VRS OUT_VRS NX
 *       one full session in Co-Simulation (instantiate, initialise, 100 steps, FMU state
 *       get/set, serialise, deserialise, free) and, if NX > 0, one in Model Exchange; run it
 *       under valgrind memcheck.
 *   fmu_driver cycles SO GUID IN_VRS OUT_VRS N
 *       N instantiate / initialise / step / free cycles after a warm-up; prints VmRSS
 *       (from /proc/self/status) after the warm-up and after the N cycles.
 *   fmu_driver loads SO GUID IN_VRS OUT_VRS N
 *       N cycles of dlopen / instantiate / initialise / step / free / dlclose after a warm-up
 *       (what fmpy's simulate_fmu does per call); prints VmRSS after the warm-up and after.
 *   fmu_driver unfreed-states SO GUID IN_VRS OUT_VRS N
 *       N cycles of instantiate / initialise / 3 x fmi2GetFMUstate and 1 x
 *       fmi2DeSerializeFMUstate never freed by the master / free; prints VmRSS likewise.
 *   fmu_driver threads SO GUID IN_VRS OUT_VRS N
 *       N instances stepped in N threads at once (released together by a barrier), then the
 *       same N runs one after another in this thread; every output of every step must be
 *       bit-identical. Instance i gets its own inputs, so cross-talk would show.
 *
 * IN_VRS and OUT_VRS are comma-separated Real value references ("-" for none).
 * Exit code 0: all good; 1: a check failed (printed); 2: usage or loading error.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

static struct {
    fmi2Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, int, double, double, int, double);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, double *);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
    fmi2Status (*DoStep)(fmi2Component, double, double, int);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, char *, size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const char *, size_t, fmi2FMUstate *);
    fmi2Status (*EnterContinuousTimeMode)(fmi2Component);
    fmi2Status (*SetTime)(fmi2Component, double);
    fmi2Status (*GetContinuousStates)(fmi2Component, double *, size_t);
    fmi2Status (*SetContinuousStates)(fmi2Component, const double *, size_t);
    fmi2Status (*GetDerivatives)(fmi2Component, double *, size_t);
    fmi2Status (*CompletedIntegratorStep)(fmi2Component, int, int *, int *);
} F;

static const char *GUID;
static fmi2ValueReference IN[64], OUT[256];
static size_t NIN, NOUT;

/* The logger: formats with vsnprintf like any master; prints errors (status >= 3). */
static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    (void)env;
    if (status >= 3) fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", status, category ? category : "?", buf);
}
static const Callbacks CALLBACKS = {logger, calloc, free, NULL, NULL};

static int fail(const char *what) {
    fprintf(stderr, "FAIL: %s\n", what);
    return 1;
}
#define CHECK(call)                                                                 \
    do {                                                                            \
        fmi2Status s_ = (call);                                                     \
        if (s_ > 1) { fprintf(stderr, "FAIL: %s -> %d (line %d)\n", #call, s_, __LINE__); return 1; } \
    } while (0)

static size_t parse_vrs(const char *s, fmi2ValueReference *out, size_t cap) {
    size_t n = 0;
    if (strcmp(s, "-") == 0) return 0;
    while (*s && n < cap) {
        out[n++] = (fmi2ValueReference)strtoul(s, (char **)&s, 10);
        if (*s == ',') s++;
    }
    return n;
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) { fprintf(stderr, "missing symbol %s\n", name); exit(2); }
    return p;
}

static void *LIB;

static void load(const char *so) {
    void *lib = LIB = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen %s: %s\n", so, dlerror()); exit(2); }
#define L(n) *(void **)&F.n = sym(lib, "fmi2" #n)
    L(Instantiate); L(FreeInstance); L(SetupExperiment); L(EnterInitializationMode);
    L(ExitInitializationMode); L(Terminate); L(Reset); L(GetReal); L(SetReal); L(DoStep);
    L(GetFMUstate); L(SetFMUstate); L(FreeFMUstate); L(SerializedFMUstateSize);
    L(SerializeFMUstate); L(DeSerializeFMUstate); L(EnterContinuousTimeMode); L(SetTime);
    L(GetContinuousStates); L(SetContinuousStates); L(GetDerivatives); L(CompletedIntegratorStep);
#undef L
    /* Except in "loads", the library is never dlclose'd: its process-lifetime data stays
       "still reachable". */
}

/* Input j of instance i at step k: different per instance, small (within every limit). */
static double input(size_t i, size_t j, int k) { return 0.001 * (double)((i * 7 + j * 3) % 11) + 1e-6 * (double)i + 1e-5 * k; }

static int init(fmi2Component c) {
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    return 0;
}

static int finite_outputs(fmi2Component c, double *y) {
    CHECK(F.GetReal(c, OUT, NOUT, y));
    for (size_t j = 0; j < NOUT; j++)
        if (!isfinite(y[j])) return fail("an output is not finite");
    return 0;
}

static int cs_session(void) {
    double u[64], y[256];
    fmi2Component c = F.Instantiate("session", 1, GUID, "file:///tmp/a%20b/", &CALLBACKS, 0, 1);
    if (!c) return fail("fmi2Instantiate (CS) returned NULL");
    if (init(c)) return 1;
    double t = 0.0, h = 0.01;
    fmi2FMUstate saved = NULL, restored = NULL;
    char *blob = NULL;
    size_t size = 0;
    for (int k = 0; k < 100; k++) {
        for (size_t j = 0; j < NIN; j++) u[j] = input(1, j, k);
        CHECK(F.SetReal(c, IN, NIN, u));
        CHECK(F.DoStep(c, t, h, 1));
        t = (k + 1) * h;
        if (finite_outputs(c, y)) return 1;
        if (k == 50) {
            CHECK(F.GetFMUstate(c, &saved));
            CHECK(F.GetFMUstate(c, &saved)); /* overwrite in place */
            CHECK(F.SerializedFMUstateSize(c, saved, &size));
            blob = malloc(size);
            CHECK(F.SerializeFMUstate(c, saved, blob, size));
        }
    }
    double end[256];
    memcpy(end, y, sizeof(double) * NOUT);
    CHECK(F.SetFMUstate(c, saved));
    CHECK(F.DeSerializeFMUstate(c, blob, size, &restored));
    CHECK(F.SetFMUstate(c, restored));
    if (F.DeSerializeFMUstate(c, blob, size / 2, &restored) != 3) return fail("truncated state accepted");
    t = 51 * h;
    for (int k = 51; k < 100; k++) {
        for (size_t j = 0; j < NIN; j++) u[j] = input(1, j, k);
        CHECK(F.SetReal(c, IN, NIN, u));
        CHECK(F.DoStep(c, t, h, 1));
        t = (k + 1) * h;
    }
    if (finite_outputs(c, y)) return 1;
    if (memcmp(end, y, sizeof(double) * NOUT) != 0) return fail("restored run differs");
    CHECK(F.FreeFMUstate(c, &saved));
    CHECK(F.FreeFMUstate(c, &restored));
    free(blob);
    CHECK(F.Terminate(c));
    CHECK(F.Reset(c));
    if (init(c)) return 1;
    CHECK(F.DoStep(c, 0.0, h, 1));
    F.FreeInstance(c);
    return 0;
}

static int me_session(size_t nx) {
    double x[64], dx[64], u[64];
    int enter, term;
    fmi2Component c = F.Instantiate("me", 0, GUID, "", &CALLBACKS, 0, 1);
    if (!c) return fail("fmi2Instantiate (ME) returned NULL");
    if (init(c)) return 1;
    CHECK(F.EnterContinuousTimeMode(c));
    double t = 0.0, h = 0.01;
    for (int k = 0; k < 100; k++) {
        for (size_t j = 0; j < NIN; j++) u[j] = input(2, j, k);
        CHECK(F.SetReal(c, IN, NIN, u));
        CHECK(F.GetContinuousStates(c, x, nx));
        CHECK(F.GetDerivatives(c, dx, nx));
        for (size_t j = 0; j < nx; j++) x[j] += h * dx[j];
        t += h;
        CHECK(F.SetTime(c, t));
        CHECK(F.SetContinuousStates(c, x, nx));
        CHECK(F.CompletedIntegratorStep(c, 1, &enter, &term));
    }
    fmi2FMUstate s = NULL;
    CHECK(F.GetFMUstate(c, &s));
    CHECK(F.SetFMUstate(c, s));
    CHECK(F.FreeFMUstate(c, &s));
    CHECK(F.Terminate(c));
    F.FreeInstance(c);
    return 0;
}

static long vm_rss_kib(void) {
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    long kib = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0) kib = strtol(line + 6, NULL, 10);
    if (f) fclose(f);
    return kib;
}

static int cycle(void) {
    double u[64];
    fmi2Component c = F.Instantiate("cycle", 1, GUID, "file:///tmp/", &CALLBACKS, 0, 0);
    if (!c) return fail("fmi2Instantiate returned NULL");
    if (init(c)) return 1;
    for (size_t j = 0; j < NIN; j++) u[j] = input(3, j, 0);
    CHECK(F.SetReal(c, IN, NIN, u));
    CHECK(F.DoStep(c, 0.0, 0.01, 1));
    F.FreeInstance(c);
    return 0;
}

/* FMU states the master never frees: fmi2FreeInstance must free them. */
static int unfreed_states_cycle(void) {
    fmi2Component c = F.Instantiate("states", 1, GUID, "file:///tmp/", &CALLBACKS, 0, 0);
    if (!c) return fail("fmi2Instantiate returned NULL");
    if (init(c)) return 1;
    CHECK(F.DoStep(c, 0.0, 0.01, 1));
    fmi2FMUstate s[4] = {NULL, NULL, NULL, NULL};
    for (int i = 0; i < 3; i++) CHECK(F.GetFMUstate(c, &s[i]));
    size_t size = 0;
    CHECK(F.SerializedFMUstateSize(c, s[0], &size));
    char *buf = malloc(size);
    CHECK(F.SerializeFMUstate(c, s[0], buf, size));
    CHECK(F.DeSerializeFMUstate(c, buf, size, &s[3]));
    free(buf);
    F.FreeInstance(c);
    return 0;
}

static int load_cycle(const char *so) {
    load(so);
    if (cycle()) return 1;
    if (dlclose(LIB) != 0) return fail("dlclose failed");
    return 0;
}

/* --- threads ------------------------------------------------------------------------------ */
#define STEPS 200
typedef struct {
    size_t index;
    double *trace; /* STEPS * NOUT outputs */
    pthread_barrier_t *barrier;
    int failed;
} Run;

static void *run(void *arg) {
    Run *r = arg;
    double u[64];
    char name[32];
    snprintf(name, sizeof name, "inst%zu", r->index);
    fmi2Component c = F.Instantiate(name, 1, GUID, "", &CALLBACKS, 0, 0);
    if (!c) { r->failed = 1; return NULL; }
    if (r->barrier) pthread_barrier_wait(r->barrier); /* all instances step at once */
    if (init(c)) { r->failed = 1; return NULL; }
    for (int k = 0; k < STEPS; k++) {
        for (size_t j = 0; j < NIN; j++) u[j] = input(r->index, j, k);
        if (F.SetReal(c, IN, NIN, u) > 1 || F.DoStep(c, k * 0.01, 0.01, 1) > 1 ||
            F.GetReal(c, OUT, NOUT, r->trace + (size_t)k * NOUT) > 1) {
            r->failed = 1;
            break;
        }
    }
    F.FreeInstance(c);
    return NULL;
}

static int threads(size_t n) {
    Run *par = calloc(n, sizeof(Run)), *ser = calloc(n, sizeof(Run));
    pthread_t *tid = calloc(n, sizeof(pthread_t));
    pthread_barrier_t barrier;
    pthread_barrier_init(&barrier, NULL, (unsigned)n);
    for (size_t i = 0; i < n; i++) {
        par[i] = (Run){i, calloc(STEPS * NOUT, sizeof(double)), &barrier, 0};
        ser[i] = (Run){i, calloc(STEPS * NOUT, sizeof(double)), NULL, 0};
    }
    for (size_t i = 0; i < n; i++)
        if (pthread_create(&tid[i], NULL, run, &par[i]) != 0) return fail("pthread_create");
    for (size_t i = 0; i < n; i++) pthread_join(tid[i], NULL);
    for (size_t i = 0; i < n; i++) run(&ser[i]);
    size_t differ = 0, distinct = 0;
    for (size_t i = 0; i < n; i++) {
        if (par[i].failed || ser[i].failed) return fail("a run failed");
        if (memcmp(par[i].trace, ser[i].trace, STEPS * NOUT * sizeof(double)) != 0) {
            differ++;
            fprintf(stderr, "instance %zu: parallel and serial outputs differ\n", i);
        }
        if (i > 0 && memcmp(ser[i].trace, ser[0].trace, STEPS * NOUT * sizeof(double)) != 0) distinct++;
    }
    printf("threads: %zu instances x %d steps x %zu outputs; %zu differ between parallel and serial; "
           "%zu of %zu differ from instance 0 (inputs differ)\n", n, STEPS, NOUT, differ, distinct, n - 1);
    return differ ? 1 : 0;
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: %s session|cycles|loads|unfreed-states|threads SO GUID IN_VRS OUT_VRS N\n", argv[0]);
        return 2;
    }
    load(argv[2]);
    GUID = argv[3];
    NIN = parse_vrs(argv[4], IN, 64);
    NOUT = parse_vrs(argv[5], OUT, 256);
    long n = strtol(argv[6], NULL, 10);
    if (strcmp(argv[1], "session") == 0) {
        if (cs_session()) return 1;
        if (n > 0 && me_session((size_t)n)) return 1;
        printf("session: ok\n");
        return 0;
    }
    if (strcmp(argv[1], "cycles") == 0) {
        for (int i = 0; i < 1000; i++)
            if (cycle()) return 1;
        long before = vm_rss_kib();
        for (long i = 0; i < n; i++)
            if (cycle()) return 1;
        long after = vm_rss_kib();
        printf("rss_kib_before=%ld rss_kib_after=%ld cycles=%ld\n", before, after, n);
        return 0;
    }
    if (strcmp(argv[1], "unfreed-states") == 0 || strcmp(argv[1], "loads") == 0) {
        int loads = strcmp(argv[1], "loads") == 0;
        if (loads) dlclose(LIB);
        for (int i = 0; i < 200; i++)
            if (loads ? load_cycle(argv[2]) : unfreed_states_cycle()) return 1;
        long before = vm_rss_kib();
        for (long i = 0; i < n; i++)
            if (loads ? load_cycle(argv[2]) : unfreed_states_cycle()) return 1;
        long after = vm_rss_kib();
        printf("rss_kib_before=%ld rss_kib_after=%ld cycles=%ld\n", before, after, n);
        return 0;
    }
    if (strcmp(argv[1], "threads") == 0) return threads((size_t)n);
    fprintf(stderr, "unknown mode %s\n", argv[1]);
    return 2;
}
