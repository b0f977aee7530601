/* A variadic fmi2CallbackLogger for tests: formats the message with vsnprintf and hands the
   result to a non-variadic sink (a Rust function) stored in the component environment. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi2_testlog_sink)(void *user, const char *instance, int status,
                                  const char *category, const char *message);

typedef struct {
    fmi2_testlog_sink sink;
    void *user;
} fmi2_testlog_env;

void fmi2_testlog_logger(void *env, const char *instance, int status, const char *category,
                         const char *format, ...) {
    fmi2_testlog_env *e = (fmi2_testlog_env *)env;
    char small[512];
    char *text = small;
    va_list ap, ap2;
    va_start(ap, format);
    va_copy(ap2, ap);
    int n = format ? vsnprintf(small, sizeof small, format, ap) : -1;
    va_end(ap);
    if (n >= (int)sizeof small) {
        text = (char *)malloc((size_t)n + 1);
        if (text) {
            vsnprintf(text, (size_t)n + 1, format, ap2);
        }
    }
    va_end(ap2);
    if (e && e->sink) {
        e->sink(e->user, instance, status, category, (n < 0 || !text) ? "<format error>" : text);
    }
    if (text != small) {
        free(text);
    }
}
