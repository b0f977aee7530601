/* A small FMI 2.0 master in portable C, built for each platform an FMU carries a binary for
 * (gcc for linux64, x86_64-w64-mingw32-gcc for win64 under Wine) so that the same sessions
 * run on every binary and their printed results can be compared line by line.
 *
 *   fmi_master session LIB GUID IN_VRS OUT_VRS NX STEPS H
 *       - "bad ..." lines: part of the bad-input list (NaN into a Real input, doStep before
 *         initialisation, a corrupt serialized state, then after initialisation an unknown
 *         value reference); each must return fmi2Error with a logged message, and the
 *         instance must then step normally;
 *       - "cs ..." lines: a Co-Simulation run of STEPS steps of H s with inputs IN_VRS driven
 *         by a fixed sequence, printing every output OUT_VRS with 17 digits;
 *       - FMU state: the state taken half-way is set back and the second half replayed, then
 *         serialised, freed, deserialised and replayed again; both replays must be bit-identical
 *         to the first run ("state ..." lines);
 *       - if NX > 0, "me ..." lines: a Model Exchange run (explicit Euler, step H, the same
 *         inputs) printing the NX states and derivatives.
 *   fmi_master panic LIB GUID VR VALUE
 *       sets Real VR to VALUE (a test build makes doStep panic on it), steps, and expects
 *       fmi2Fatal with the panic message logged; then a second instance must still work.
 *   fmi_master loads LIB GUID N H
 *       N cycles of load / instantiate / initialise / one step of H s / free / unload after
 *       20 warm-up cycles (what fmpy's simulate_fmu does per call); prints the process's
 *       memory (working set) after the warm-up and after the N cycles, in KiB.
 *   fmi_master bare-loads LIB GUID N H
 *       the same cycles with no fmi2 call (load, resolve the symbols, unload): the host's own
 *       cost of loading a library, the baseline of "loads".
 *
 * IN_VRS and OUT_VRS are comma-separated Real value references ("-" for none).
 * Exit code 0: all checks held; 1: a check failed (printed); 2: usage or loading error.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#include <psapi.h>
typedef HMODULE Lib;
/* The DLL's own directory is searched for its dependencies, as FMI masters do. */
static Lib lib_open(const char *path) { return LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH); }
static void *lib_sym(Lib lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static const char *lib_error(void) {
    static char buf[64];
    snprintf(buf, sizeof buf, "LoadLibrary error %lu", (unsigned long)GetLastError());
    return buf;
}
static void lib_close(Lib lib) { FreeLibrary(lib); }
static long memory_kib(void) {
    PROCESS_MEMORY_COUNTERS pmc;
    if (!GetProcessMemoryInfo(GetCurrentProcess(), &pmc, sizeof pmc)) return -1;
    return (long)(pmc.WorkingSetSize / 1024);
}
#else
#include <dlfcn.h>
typedef void *Lib;
static Lib lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(Lib lib, const char *name) { return dlsym(lib, name); }
static const char *lib_error(void) { return dlerror(); }
static void lib_close(Lib lib) { dlclose(lib); }
static long memory_kib(void) {
    char line[256];
    long kib = -1;
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "VmRSS: %ld", &kib) == 1) break;
    fclose(f);
    return kib;
}
#endif

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
enum { fmi2OK = 0, fmi2Error = 3, fmi2Fatal = 4 };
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

static const char *g_guid;
static fmi2ValueReference g_in[64], g_out[256];
static size_t g_nin, g_nout;
static int n_logged;
static char last_message[2048];

/* The logger formats with vsnprintf like any master and keeps the last error message. */
static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *fmt, ...) {
    va_list ap;
    (void)env;
    (void)name;
    (void)category;
    if (status < fmi2Error) return;
    va_start(ap, fmt);
    vsnprintf(last_message, sizeof last_message, fmt, ap);
    va_end(ap);
    n_logged++;
}
static const Callbacks CALLBACKS = {logger, calloc, free, NULL, NULL};

static int failed;
#define CHECK(call)                                                                      \
    do {                                                                                 \
        fmi2Status s_ = (call);                                                          \
        if (s_ != fmi2OK) {                                                                  \
            printf("FAIL line %d: %s returned %d: %s\n", __LINE__, #call, s_, last_message); \
            exit(1);                                                                     \
        }                                                                                \
    } while (0)

static size_t parse_vrs(const char *text, fmi2ValueReference *out, size_t cap) {
    size_t n = 0;
    const char *p = text;
    if (strcmp(text, "-") == 0) return 0;
    while (*p && n < cap) {
        char *end;
        out[n++] = (fmi2ValueReference)strtoul(p, &end, 10);
        p = *end == ',' ? end + 1 : end;
        if (end == p && *end != ',') break;
    }
    return n;
}

static Lib load(const char *path) {
    Lib lib = lib_open(path);
    if (!lib) {
        fprintf(stderr, "cannot load %s: %s\n", path, lib_error());
        exit(2);
    }
#define L(name)                                                        \
    do {                                                               \
        *(void **)&F.name = lib_sym(lib, "fmi2" #name);                \
        if (!F.name) {                                                 \
            fprintf(stderr, "%s does not export fmi2%s\n", path, #name); \
            exit(2);                                                   \
        }                                                              \
    } while (0)
    L(Instantiate); L(FreeInstance); L(SetupExperiment); L(EnterInitializationMode);
    L(ExitInitializationMode); L(GetReal); L(SetReal); L(DoStep); L(GetFMUstate);
    L(SetFMUstate); L(FreeFMUstate); L(SerializedFMUstateSize); L(SerializeFMUstate);
    L(DeSerializeFMUstate); L(EnterContinuousTimeMode); L(SetTime); L(GetContinuousStates);
    L(SetContinuousStates); L(GetDerivatives); L(CompletedIntegratorStep);
#undef L
    return lib;
}

/* One bad call: it must return fmi2Error and log why. */
static void expect_error(const char *what, fmi2Status s, int logged_before) {
    int logged = n_logged > logged_before;
    printf("bad %s status=%d logged=%d message=%s\n", what, s, logged, logged ? last_message : "");
    if (s != fmi2Error || !logged) failed = 1;
}

static void bad_inputs(void) {
    fmi2Component c = F.Instantiate("bad", 1, g_guid, "", &CALLBACKS, 0, 0);
    fmi2ValueReference unknown = 987654;
    double nan = NAN, y = 0.0;
    int before;
    char garbage[64];
    fmi2FMUstate st = NULL;
    if (!c) {
        printf("FAIL: fmi2Instantiate returned NULL: %s\n", last_message);
        exit(1);
    }
    if (g_nin > 0) {
        before = n_logged;
        expect_error("nan-input", F.SetReal(c, g_in, 1, &nan), before);
    }
    before = n_logged;
    expect_error("step-before-init", F.DoStep(c, 0.0, 0.01, 1), before);
    memset(garbage, 0x5a, sizeof garbage);
    before = n_logged;
    expect_error("corrupt-state", F.DeSerializeFMUstate(c, garbage, sizeof garbage, &st), before);
    /* The instance is still usable. */
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    before = n_logged;
    expect_error("unknown-vr", F.GetReal(c, &unknown, 1, &y), before);
    CHECK(F.DoStep(c, 0.0, 0.01, 1));
    if (g_nout > 0) CHECK(F.GetReal(c, g_out, 1, &y));
    printf("bad then-usable step=ok\n");
    F.FreeInstance(c);
}

/* The input sequence: small deterministic values around the start (exact binary fractions,
 * so every platform sets the very same numbers). */
static void set_inputs(fmi2Component c, int k) {
    double u[64];
    size_t i;
    for (i = 0; i < g_nin; i++) u[i] = (double)(((k + 3 * (int)i) % 9) - 4) / 512.0;
    if (g_nin > 0) CHECK(F.SetReal(c, g_in, g_nin, u));
}

static void print_row(const char *tag, int k, double t, const double *v, size_t n) {
    size_t i;
    printf("%s %d %.17g", tag, k, t);
    for (i = 0; i < n; i++) printf(" %.17g", v[i]);
    printf("\n");
}

static void replay(fmi2Component c, int from, int steps, double h, const double *ref, const char *how) {
    double y[256];
    int k, same = 1;
    for (k = from; k < steps; k++) {
        set_inputs(c, k);
        CHECK(F.DoStep(c, k * h, h, 1));
        CHECK(F.GetReal(c, g_out, g_nout, y));
        if (memcmp(y, ref + (size_t)k * g_nout, g_nout * sizeof(double)) != 0) same = 0;
    }
    printf("state %s replay=%s\n", how, same ? "identical" : "DIFFERENT");
    if (!same) failed = 1;
}

static void cs_session(int steps, double h) {
    fmi2Component c = F.Instantiate("cs", 1, g_guid, "", &CALLBACKS, 0, 0);
    double *ys = calloc((size_t)steps * g_nout + 1, sizeof(double));
    fmi2FMUstate half = NULL, back = NULL;
    size_t size = 0;
    char *bytes;
    int k, mid = steps / 2;
    if (!c) {
        printf("FAIL: fmi2Instantiate returned NULL: %s\n", last_message);
        exit(1);
    }
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    for (k = 0; k < steps; k++) {
        if (k == mid) CHECK(F.GetFMUstate(c, &half));
        set_inputs(c, k);
        CHECK(F.DoStep(c, k * h, h, 1));
        CHECK(F.GetReal(c, g_out, g_nout, ys + (size_t)k * g_nout));
        print_row("cs", k, (k + 1) * h, ys + (size_t)k * g_nout, g_nout);
    }
    CHECK(F.SetFMUstate(c, half));
    replay(c, mid, steps, h, ys, "get/set");
    CHECK(F.SerializedFMUstateSize(c, half, &size));
    bytes = malloc(size);
    CHECK(F.SerializeFMUstate(c, half, bytes, size));
    CHECK(F.FreeFMUstate(c, &half));
    CHECK(F.DeSerializeFMUstate(c, bytes, size, &back));
    CHECK(F.SetFMUstate(c, back));
    replay(c, mid, steps, h, ys, "serialized");
    printf("state bytes=%lu\n", (unsigned long)size);
    CHECK(F.FreeFMUstate(c, &back));
    free(bytes);
    free(ys);
    F.FreeInstance(c);
}

static void me_session(size_t nx, int steps, double h) {
    fmi2Component c = F.Instantiate("me", 0, g_guid, "", &CALLBACKS, 0, 0);
    double x[64], dx[64];
    int k, enter = 0, terminate = 0;
    size_t i;
    if (!c || nx > 64) {
        printf("FAIL: fmi2Instantiate (ME) returned NULL: %s\n", last_message);
        exit(1);
    }
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    CHECK(F.EnterContinuousTimeMode(c));
    for (k = 0; k < steps; k++) {
        CHECK(F.SetTime(c, k * h));
        set_inputs(c, k);
        CHECK(F.GetContinuousStates(c, x, nx));
        CHECK(F.GetDerivatives(c, dx, nx));
        print_row("me-x", k, k * h, x, nx);
        print_row("me-dx", k, k * h, dx, nx);
        for (i = 0; i < nx; i++) x[i] += h * dx[i];
        CHECK(F.SetContinuousStates(c, x, nx));
        CHECK(F.CompletedIntegratorStep(c, 1, &enter, &terminate));
    }
    F.FreeInstance(c);
}

static int panic_session(fmi2ValueReference vr, double value) {
    fmi2Component c = F.Instantiate("panic", 1, g_guid, "", &CALLBACKS, 0, 0);
    fmi2Status s;
    int before;
    double y = 0.0;
    if (!c) return 2;
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    CHECK(F.SetReal(c, &vr, 1, &value));
    before = n_logged;
    s = F.DoStep(c, 0.0, 0.01, 1);
    printf("panic status=%d logged=%d message=%s\n", s, n_logged > before, n_logged > before ? last_message : "");
    if (s != fmi2Fatal || n_logged == before || !strstr(last_message, "panic")) failed = 1;
    F.FreeInstance(c);
    /* The process and the library survive: a new instance steps normally. */
    c = F.Instantiate("after", 1, g_guid, "", &CALLBACKS, 0, 0);
    if (!c) return 1;
    CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(F.EnterInitializationMode(c));
    CHECK(F.ExitInitializationMode(c));
    CHECK(F.DoStep(c, 0.0, 0.01, 1));
    CHECK(F.GetReal(c, &vr, 1, &y));
    printf("panic then-usable step=ok\n");
    F.FreeInstance(c);
    return failed;
}

static int loads_session(const char *path, int n, double h, int bare) {
    enum { WARMUP = 20 };
    long before = 0;
    for (int k = 0; k < WARMUP + n; k++) {
        Lib lib;
        fmi2Component c;
        if (k == WARMUP) before = memory_kib();
        lib = load(path);
        if (bare) {
            lib_close(lib);
            continue;
        }
        c = F.Instantiate("loads", 1, g_guid, "", &CALLBACKS, 0, 0);
        if (!c) {
            printf("FAIL: fmi2Instantiate returned NULL in cycle %d: %s\n", k, last_message);
            return 1;
        }
        CHECK(F.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
        CHECK(F.EnterInitializationMode(c));
        CHECK(F.ExitInitializationMode(c));
        CHECK(F.DoStep(c, 0.0, h, 1));
        F.FreeInstance(c);
        lib_close(lib);
    }
    printf("loads memory_kib_before=%ld memory_kib_after=%ld cycles=%d\n", before, memory_kib(), n);
    return before < 0;
}

int main(int argc, char **argv) {
    if (argc == 6 && strcmp(argv[1], "panic") == 0) {
        g_guid = argv[3];
        load(argv[2]);
        return panic_session((fmi2ValueReference)strtoul(argv[4], NULL, 10), strtod(argv[5], NULL));
    }
    if (argc == 6 && (strcmp(argv[1], "loads") == 0 || strcmp(argv[1], "bare-loads") == 0)) {
        g_guid = argv[3];
        return loads_session(argv[2], atoi(argv[4]), strtod(argv[5], NULL), argv[1][0] == 'b');
    }
    if (argc != 9 || strcmp(argv[1], "session") != 0) {
        fprintf(stderr, "usage: fmi_master session LIB GUID IN_VRS OUT_VRS NX STEPS H\n"
                        "       fmi_master panic LIB GUID VR VALUE\n"
                        "       fmi_master loads|bare-loads LIB GUID N H\n");
        return 2;
    }
    g_guid = argv[3];
    g_nin = parse_vrs(argv[4], g_in, 64);
    g_nout = parse_vrs(argv[5], g_out, 256);
    load(argv[2]);
    bad_inputs();
    cs_session(atoi(argv[7]), strtod(argv[8], NULL));
    if (atoi(argv[6]) > 0) me_session((size_t)atoi(argv[6]), atoi(argv[7]), strtod(argv[8], NULL));
    return failed;
}
