/* The few HAL and RTAPI functions LinuxCNC's genhexkins.so calls, so that `make compare` can
 * load it outside LinuxCNC (benches/compare/genhexkins.py compiles this with cc at run time
 * and loads it RTLD_GLOBAL before genhexkins.so). Every pin gets its own zeroed 8-byte cell,
 * recorded by name so the loader can read and set it (stub_pin). Also a timing loop that calls
 * the kinematics from C, without the cost of a ctypes call. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_PINS 256
static char pin_names[MAX_PINS][64];
static void *pin_cells[MAX_PINS];
static int pin_count;

static int new_pin(void **data_ptr_addr, const char *name) {
    if (pin_count >= MAX_PINS) return -1;
    void *cell = calloc(1, 8);
    if (!cell) return -1;
    snprintf(pin_names[pin_count], sizeof pin_names[0], "%s", name);
    pin_cells[pin_count++] = cell;
    *data_ptr_addr = cell;
    return 0;
}

static int new_pinv(void **data_ptr_addr, const char *fmt, va_list ap) {
    char name[64];
    vsnprintf(name, sizeof name, fmt, ap);
    return new_pin(data_ptr_addr, name);
}

/* The pin's cell, or NULL. */
void *stub_pin(const char *name) {
    for (int i = 0; i < pin_count; i++)
        if (strcmp(pin_names[i], name) == 0) return pin_cells[i];
    return NULL;
}

int hal_init(const char *name) { (void)name; return 1; }
int hal_exit(int comp_id) { (void)comp_id; return 0; }
int hal_ready(int comp_id) { (void)comp_id; return 0; }
void *hal_malloc(long int size) { return calloc(1, (size_t)size); }

int hal_pin_bit_new(const char *name, int dir, void **data_ptr_addr, int comp_id) {
    (void)dir; (void)comp_id;
    return new_pin(data_ptr_addr, name);
}
int hal_pin_s32_new(const char *name, int dir, void **data_ptr_addr, int comp_id) {
    (void)dir; (void)comp_id;
    return new_pin(data_ptr_addr, name);
}
#define NEWF(kind)                                                                   \
    int hal_pin_##kind##_newf(int dir, void **data_ptr_addr, int comp_id,            \
                              const char *fmt, ...) {                                \
        (void)dir; (void)comp_id;                                                    \
        va_list ap;                                                                  \
        va_start(ap, fmt);                                                           \
        int r = new_pinv(data_ptr_addr, fmt, ap);                                    \
        va_end(ap);                                                                  \
        return r;                                                                    \
    }
NEWF(bit)
NEWF(float)
NEWF(u32)
NEWF(s32)

/* Informational prints are dropped; errors (level 1, RTAPI_MSG_ERR) go to stderr. */
void rtapi_print(const char *fmt, ...) {
    (void)fmt;
}
void rtapi_print_msg(int level, const char *fmt, ...) {
    if (level > 1) return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
}

typedef struct { double x, y, z, a, b, c, u, v, w; } EmcPose;
typedef int (*inverse_fn)(const EmcPose *, double *, const unsigned long *, unsigned long *);
typedef int (*forward_fn)(const double *, EmcPose *, const unsigned long *, unsigned long *);

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* n inverse kinematics from C; the seconds taken, or -1 when a call fails. */
double stub_time_inverse(inverse_fn f, int n, const EmcPose *poses, double *joints) {
    unsigned long iflags = 0, fflags = 0;
    double t0 = now();
    for (int i = 0; i < n; i++)
        if (f(&poses[i], &joints[6 * i], &iflags, &fflags) != 0) return -1.0;
    return now() - t0;
}

/* n forward kinematics from C, each from its own guess (overwritten with the answer); the
 * seconds taken, or -1 when a call fails. */
double stub_time_forward(forward_fn f, int n, const double *joints, EmcPose *poses) {
    unsigned long iflags = 0, fflags = 0;
    double t0 = now();
    for (int i = 0; i < n; i++)
        if (f(&joints[6 * i], &poses[i], &fflags, &iflags) != 0) return -1.0;
    return now() - t0;
}
