/* The fmi2CallbackLogger the master hands to every FMU.
 *
 * FMI 2.0 declares the logger as a printf-style variadic function:
 *     void logger(fmi2ComponentEnvironment, fmi2String instanceName,
 *                 fmi2Status, fmi2String category, fmi2String message, ...);
 * Stable Rust can call variadic C functions but cannot define one, so this
 * shim formats the message with vsnprintf and passes the finished text to
 * pneutronic_log_message (src/import/log.rs), a plain Rust function.
 * The status arrives as an int: a value outside the enum is then something
 * Rust can report, not undefined behaviour. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void pneutronic_log_message(void *env, const char *instance, int status,
                            const char *category, const char *message);

void pneutronic_fmi2_logger(void *env, const char *instance, int status,
                            const char *category, const char *message, ...) {
    char small[1024];
    va_list args;
    int n;
    if (message == NULL) {
        pneutronic_log_message(env, instance, status, category, "(NULL message)");
        return;
    }
    va_start(args, message);
    n = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (n < 0) {
        /* A format the C library refuses: pass the raw text on. */
        pneutronic_log_message(env, instance, status, category, message);
    } else if ((size_t)n < sizeof small) {
        pneutronic_log_message(env, instance, status, category, small);
    } else {
        /* Long message: format again into a buffer of the right size. */
        char *big = malloc((size_t)n + 1);
        if (big == NULL) {
            pneutronic_log_message(env, instance, status, category, small);
            return;
        }
        va_start(args, message);
        vsnprintf(big, (size_t)n + 1, message, args);
        va_end(args);
        pneutronic_log_message(env, instance, status, category, big);
        free(big);
    }
}
