/* fmi2CallbackLogger for the master: formats the FMU's printf-style message (which stable Rust cannot do for a
 * C-variadic call) and hands the finished text to the Rust sink stored at the start of the environment. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*railrig_sink)(void *env, const char *instance, int status, const char *category, const char *message);

/* The component environment the master passes to fmi2Instantiate starts with this field. */
typedef struct {
    railrig_sink sink;
} railrig_env_head;

void railrig_fmi2_logger(void *env, const char *instance, int status, const char *category, const char *message, ...) {
    if (env == NULL) {
        return;
    }
    railrig_env_head *head = (railrig_env_head *)env;
    if (message == NULL) {
        head->sink(env, instance, status, category, "(null message)");
        return;
    }
    char small[1024];
    va_list ap;
    va_start(ap, message);
    int n = vsnprintf(small, sizeof small, message, ap);
    va_end(ap);
    if (n < 0) {
        head->sink(env, instance, status, category, message);
        return;
    }
    if ((size_t)n < sizeof small) {
        head->sink(env, instance, status, category, small);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (big == NULL) {
        head->sink(env, instance, status, category, small);
        return;
    }
    va_start(ap, message);
    vsnprintf(big, (size_t)n + 1, message, ap);
    va_end(ap);
    head->sink(env, instance, status, category, big);
    free(big);
}
