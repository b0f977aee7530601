/* Runs N Co-Simulation doSteps of 0.01 s of one FMU binary, optionally each followed by one
 * fmi2GetReal, for instruction counts under callgrind (benchmarks/run_all.py runs it at two N
 * and takes the difference, so that loading and initialisation cancel). A master in C, as
 * fmpy's ctypes calls are, without fmpy's own cost, which moves between runs by more than the
 * FMU's.
 *
 *   fmi_step_cost SO GUID RESOURCE_URI N GET_VRS PRE_BOOLS PRE_REALS TRIM
 *
 * GET_VRS: value references read after each step, comma-separated ("-": none);
 * PRE_BOOLS, PRE_REALS: "vr=value,..." set before initialisation ("-": none);
 * TRIM: "t1,t2,t3:c1,c2,c3,c4,c5": after initialisation read t1..t3 and set c1 = t1,
 * c2 = c3 = t2, c4 = c5 = t3 (AUVPlant's trim commands held; "-": none). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *Component;
typedef int Status;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free_memory)(void *);
    void *step_finished;
    void *environment;
} Callbacks;

static void quiet(void *env, const char *name, int status, const char *category, const char *msg, ...) {
    (void)env; (void)name; (void)status; (void)category; (void)msg;
}

/* Parses "a,b,c" (or "a=x,b=y" with values) into at most max entries; returns the count. */
static int parse(const char *s, unsigned *vr, double *val, int max) {
    int n = 0;
    if (strcmp(s, "-") == 0 || *s == 0) return 0;
    while (*s && n < max) {
        char *end;
        vr[n] = (unsigned)strtoul(s, &end, 10);
        if (val) val[n] = (*end == '=') ? strtod(end + 1, &end) : 0.0;
        n++;
        s = (*end == ',') ? end + 1 : end;
    }
    return n;
}

int main(int argc, char **argv) {
    if (argc != 9) {
        fprintf(stderr, "usage: %s SO GUID URI N GET_VRS PRE_BOOLS PRE_REALS TRIM\n", argv[0]);
        return 2;
    }
    void *h = dlopen(argv[1], RTLD_NOW);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int) =
        (Component (*)(const char *, int, const char *, const char *, const Callbacks *, int, int))dlsym(h, "fmi2Instantiate");
    Status (*setup)(Component, int, double, double, int, double) =
        (Status (*)(Component, int, double, double, int, double))dlsym(h, "fmi2SetupExperiment");
    Status (*enter)(Component) = (Status (*)(Component))dlsym(h, "fmi2EnterInitializationMode");
    Status (*leave)(Component) = (Status (*)(Component))dlsym(h, "fmi2ExitInitializationMode");
    Status (*do_step)(Component, double, double, int) = (Status (*)(Component, double, double, int))dlsym(h, "fmi2DoStep");
    Status (*get_real)(Component, const unsigned *, size_t, double *) =
        (Status (*)(Component, const unsigned *, size_t, double *))dlsym(h, "fmi2GetReal");
    Status (*set_real)(Component, const unsigned *, size_t, const double *) =
        (Status (*)(Component, const unsigned *, size_t, const double *))dlsym(h, "fmi2SetReal");
    Status (*set_boolean)(Component, const unsigned *, size_t, const int *) =
        (Status (*)(Component, const unsigned *, size_t, const int *))dlsym(h, "fmi2SetBoolean");
    Callbacks cb = {quiet, calloc, free, NULL, NULL};
    Component c = instantiate("step_cost", 1 /* fmi2CoSimulation */, argv[2], argv[3], &cb, 0, 0);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
    long n = atol(argv[4]);
    unsigned get[64], vr[64], trim[8];
    double val[64];
    int n_get = parse(argv[5], get, NULL, 64);
    int k = parse(argv[6], vr, val, 64);
    for (int i = 0; i < k; i++) {
        int b = val[i] != 0.0;
        set_boolean(c, &vr[i], 1, &b);
    }
    k = parse(argv[7], vr, val, 64);
    if (k) set_real(c, vr, (size_t)k, val);
    setup(c, 0, 0.0, 0.0, 0, 0.0);
    enter(c);
    leave(c);
    if (strcmp(argv[8], "-") != 0) {
        char *colon = strchr(argv[8], ':');
        if (!colon) { fprintf(stderr, "TRIM needs t1,t2,t3:c1,..,c5\n"); return 2; }
        *colon = 0;
        double t[3], u[5];
        if (parse(argv[8], trim, NULL, 3) != 3 || parse(colon + 1, trim + 3, NULL, 5) != 5) {
            fprintf(stderr, "TRIM needs 3 and 5 value references\n");
            return 2;
        }
        get_real(c, trim, 3, t);
        u[0] = t[0]; u[1] = u[2] = t[1]; u[3] = u[4] = t[2];
        set_real(c, trim + 3, 5, u);
    }
    double out[64], sum = 0.0;
    for (long i = 0; i < n; i++) {
        if (do_step(c, (double)i * 0.01, 0.01, 1) > 1) { fprintf(stderr, "fmi2DoStep failed at step %ld\n", i); return 1; }
        if (n_get) { get_real(c, get, (size_t)n_get, out); sum += out[0]; }
    }
    printf("%g\n", sum);
    return 0;
}
