// SPDX-License-Identifier: GPL-2.0-or-later
/*
 * make linuxcnc-test, part (a): genhexkins.so and hexakins.so loaded side by side, outside
 * LinuxCNC, with the few HAL and RTAPI functions a kinematics module calls defined here
 * (linked with -rdynamic, so the modules resolve them from this program), and their IK and
 * FK compared on 1,000 seeded poses of the sample hexapod's workspace.
 *
 *   compare_kins GENHEXKINS.so HEXAKINS.so
 *
 * Exits 1 on any difference beyond the tolerances (IK 1e-12 in; FK 1e-9 in and deg), on a
 * FK failure of either module, and 2 on bad usage or a module that does not load.
 */

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rtapi.h"
#include "hal.h"
#include "kinematics.h"

/* ---- the HAL and RTAPI a kinematics module calls, each pin a zeroed double-sized cell ---- */

#define MAX_PINS 512
static struct {
    char name[HAL_NAME_LEN + 1];
    void *cell;
} pins[MAX_PINS];
static int npins = 0;
static int ncomps = 0;

static void *new_pin(const char *name)
{
    if (npins == MAX_PINS) {
        fprintf(stderr, "compare_kins: too many pins\n");
        exit(2);
    }
    snprintf(pins[npins].name, sizeof pins[npins].name, "%s", name);
    pins[npins].cell = calloc(1, sizeof(double));
    return pins[npins++].cell;
}

static void *pin(const char *name)
{
    int i;
    /* The newest pin of that name: a second copy of a module shadows the first's. */
    for (i = npins - 1; i >= 0; i--) {
        if (!strcmp(pins[i].name, name)) {
            return pins[i].cell;
        }
    }
    fprintf(stderr, "compare_kins: no pin %s\n", name);
    exit(2);
}

#define PIN_NEWF(fn, type)                                                                    \
    int fn(hal_pin_dir_t dir, type **data_ptr_addr, int comp_id, const char *fmt, ...)        \
    {                                                                                         \
        char name[HAL_NAME_LEN + 1];                                                          \
        va_list ap;                                                                           \
        (void)dir;                                                                            \
        (void)comp_id;                                                                        \
        va_start(ap, fmt);                                                                    \
        vsnprintf(name, sizeof name, fmt, ap);                                                \
        va_end(ap);                                                                           \
        *data_ptr_addr = new_pin(name);                                                       \
        return 0;                                                                             \
    }
PIN_NEWF(hal_pin_float_newf, hal_float_t)
PIN_NEWF(hal_pin_u32_newf, hal_u32_t)
PIN_NEWF(hal_pin_s32_newf, hal_s32_t)
PIN_NEWF(hal_pin_bit_newf, hal_bit_t)

int hal_pin_bit_new(const char *name, hal_pin_dir_t dir, hal_bit_t **data_ptr_addr, int comp_id)
{
    (void)dir;
    (void)comp_id;
    *data_ptr_addr = new_pin(name);
    return 0;
}

int hal_pin_s32_new(const char *name, hal_pin_dir_t dir, hal_s32_t **data_ptr_addr, int comp_id)
{
    (void)dir;
    (void)comp_id;
    *data_ptr_addr = new_pin(name);
    return 0;
}

int hal_init(const char *name)
{
    (void)name;
    return ++ncomps;
}
int hal_ready(int comp_id)
{
    (void)comp_id;
    return 0;
}
int hal_exit(int comp_id)
{
    (void)comp_id;
    return 0;
}
void *hal_malloc(long int size)
{
    return calloc(1, (size_t)size);
}
void rtapi_print(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
}
void rtapi_print_msg(msg_level_t level, const char *fmt, ...)
{
    va_list ap;
    if (level > RTAPI_MSG_WARN) {
        return;
    }
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
}

/* ---- the two modules ---- */

typedef int (*fwd_fn)(const double *, EmcPose *, const KINEMATICS_FORWARD_FLAGS *,
                      KINEMATICS_INVERSE_FLAGS *);
typedef int (*inv_fn)(const EmcPose *, double *, const KINEMATICS_INVERSE_FLAGS *,
                      KINEMATICS_FORWARD_FLAGS *);

struct kins {
    const char *name;
    fwd_fn fwd;
    inv_fn inv;
    int (*sw)(int);
    hal_u32_t *last_iter, *max_iter;
    hal_float_t *criterion;
};

static int expect_load_failure = 0;

/* Loads a module as rtapi_app does: its string parameters (NAME, VALUE pairs, NULL-ended)
 * set through their rtapi_info_address_NAME, then rtapi_app_main. */
static void load(const char *path, const char *prefix, struct kins *k, const char **params)
{
    char name[64];
    int (*main_fn)(void);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        fprintf(stderr, "compare_kins: %s\n", dlerror());
        exit(2);
    }
    for (; params && params[0]; params += 2) {
        void **address;
        snprintf(name, sizeof name, "rtapi_info_address_%s", params[0]);
        address = dlsym(h, name);
        if (!address) {
            fprintf(stderr, "compare_kins: %s has no parameter %s\n", path, params[0]);
            exit(2);
        }
        *(const char **)*address = params[1];
    }
    main_fn = (int (*)(void))dlsym(h, "rtapi_app_main");
    k->fwd = (fwd_fn)dlsym(h, "kinematicsForward");
    k->inv = (inv_fn)dlsym(h, "kinematicsInverse");
    k->sw = (int (*)(int))dlsym(h, "kinematicsSwitch");
    if (!main_fn || !k->fwd || !k->inv || !dlsym(h, "kinematicsType") ||
        !dlsym(h, "kinematicsSwitchable") || !k->sw) {
        fprintf(stderr, "compare_kins: %s lacks a kinematics entry point\n", path);
        exit(2);
    }
    if (main_fn() != 0) {
        if (expect_load_failure) {
            printf("compare_kins: %s refused to load, as expected\n", path);
            exit(0);
        }
        fprintf(stderr, "compare_kins: %s: rtapi_app_main failed\n", path);
        exit(2);
    }
    if (expect_load_failure) {
        printf("compare_kins: FAILED: %s loaded\n", path);
        exit(1);
    }
    k->name = prefix;
    snprintf(name, sizeof name, "%s.last-iterations", prefix);
    k->last_iter = pin(name);
    snprintf(name, sizeof name, "%s.max-iterations", prefix);
    k->max_iter = pin(name);
    snprintf(name, sizeof name, "%s.convergence-criterion", prefix);
    k->criterion = pin(name);
}

/* ---- poses ---- */

static uint64_t rng = 0x9E3779B97F4A7C15ull; /* splitmix64, fixed seed */
static double uniform(double lo, double hi)
{
    uint64_t z = (rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * ((double)(z >> 11) / 9007199254740992.0);
}

#define N 1000
static EmcPose poses[N];

static EmcPose make_pose(double x, double y, double z, double a, double b, double c)
{
    EmcPose p;
    memset(&p, 0, sizeof p);
    p.tran.x = x;
    p.tran.y = y;
    p.tran.z = z;
    p.a = a;
    p.b = b;
    p.c = c;
    return p;
}

static double pose_diff(const EmcPose *p, const EmcPose *q)
{
    double d[6] = {p->tran.x - q->tran.x, p->tran.y - q->tran.y, p->tran.z - q->tran.z,
                   p->a - q->a, p->b - q->b, p->c - q->c};
    double m = 0.0;
    int i;
    for (i = 0; i < 6; i++) {
        m = fmax(m, fabs(d[i]));
    }
    return m;
}

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The mean time of one call over the N poses, ns: the median of 15 rounds, and into *best
 * the fastest (the least disturbed by other work on the machine). */
static double time_fk(struct kins *k, double joints[N][6], const EmcPose *guesses, double *best)
{
    double rounds[15], sink = 0.0;
    KINEMATICS_FORWARD_FLAGS ff = 0;
    KINEMATICS_INVERSE_FLAGS iflags = 0;
    int r, i;
    for (r = 0; r < 15; r++) {
        double t0 = now_ns();
        for (i = 0; i < N; i++) {
            EmcPose p = guesses[i];
            k->fwd(joints[i], &p, &ff, &iflags);
            sink += p.tran.z;
        }
        rounds[r] = (now_ns() - t0) / N;
    }
    qsort(rounds, 15, sizeof rounds[0], cmp_double);
    *best = rounds[0];
    return sink == 12345.0 ? 0.0 : rounds[7];
}

static double time_ik(struct kins *k, double *best)
{
    double rounds[15], sink = 0.0, l[6];
    KINEMATICS_FORWARD_FLAGS ff = 0;
    KINEMATICS_INVERSE_FLAGS iflags = 0;
    int r, i;
    for (r = 0; r < 15; r++) {
        double t0 = now_ns();
        for (i = 0; i < N; i++) {
            k->inv(&poses[i], l, &iflags, &ff);
            sink += l[0];
        }
        rounds[r] = (now_ns() - t0) / N;
    }
    qsort(rounds, 15, sizeof rounds[0], cmp_double);
    *best = rounds[0];
    return sink == 12345.0 ? 0.0 : rounds[7];
}

struct fk_stats {
    double max_vs_other, max_vs_true, mean_iter;
    unsigned max_iter, failures;
};

/* FK of every pose's strut lengths (genhexkins' IK) from guesses[i]; the answers into out. */
static void run_fk(struct kins *k, int gen, double joints[N][6], const EmcPose *guesses,
                   EmcPose *out, struct fk_stats *s)
{
    KINEMATICS_FORWARD_FLAGS ff = 0;
    KINEMATICS_INVERSE_FLAGS iflags = 0;
    double sum = 0.0;
    int i;
    memset(s, 0, sizeof *s);
    for (i = 0; i < N; i++) {
        unsigned it;
        out[i] = guesses[i];
        /* genhexkins' kinematicsForward (switchkins) solves twice, the second time from its
         * answer for the vismach GUI pins, and last-iterations tells the second: the first
         * solve's count is max-iterations, reset before each call. */
        *k->max_iter = 0;
        if (k->fwd(joints[i], &out[i], &ff, &iflags) != 0) {
            s->failures++;
            continue;
        }
        it = gen ? *k->max_iter : *k->last_iter;
        sum += it;
        if (it > s->max_iter) {
            s->max_iter = it;
        }
        s->max_vs_true = fmax(s->max_vs_true, pose_diff(&out[i], &poses[i]));
    }
    s->mean_iter = sum / N;
}

int main(int argc, char **argv)
{
    static double joints[N][6], guess_ik[6];
    static EmcPose near[N], home[N], gen_out[N], hexa_out[N];
    struct kins gen, hexa;
    KINEMATICS_FORWARD_FLAGS ff = 0;
    KINEMATICS_INVERSE_FLAGS iflags = 0;
    struct fk_stats gs, hs;
    double ik_max = 0.0, t_gen, t_hexa, b_gen, b_hexa;
    int i, j, bad = 0, set;
    const char *set_name[2] = {"one servo cycle away (the last feedback)", "from home 0 0 20 0 0 0"};
    const double criterion = 1e-12;

    setvbuf(stdout, NULL, _IOLBF, 0);
    if (argc == 4 && !strcmp(argv[1], "--refuses")) {
        const char *params[] = {"machine", argv[3], NULL};
        expect_load_failure = 1;
        load(argv[2], "hexakins", &hexa, params);
    }
    if (argc != 3 && argc != 5) {
        fprintf(stderr, "usage: compare_kins GENHEXKINS.so HEXAKINS.so [HEXAKINS_COPY.so "
                        "MACHINE_FILE]\n");
        return 2;
    }
    load(argv[1], "genhexkins", &gen, NULL);
    load(argv[2], "hexakins", &hexa, NULL);

    /* The sample's reachable workspace (docs/linuxcnc.md): X, Y within 5 in of the axis,
     * Z 15..25 in, A, B, C within 10 deg. */
    for (i = 0; i < N; i++) {
        double x = uniform(-5, 5), y = uniform(-5, 5), z = uniform(15, 25);
        double a = uniform(-10, 10), b = uniform(-10, 10), c = uniform(-10, 10);
        poses[i] = make_pose(x, y, z, a, b, c);
        /* One servo cycle (1 ms) at the INI's MAX_LINEAR_VELOCITY 10 in/s and
         * MAX_ANGULAR_VELOCITY 6 deg/s. */
        near[i] = make_pose(x + uniform(-0.01, 0.01), y + uniform(-0.01, 0.01),
                            z + uniform(-0.01, 0.01), a + uniform(-0.006, 0.006),
                            b + uniform(-0.006, 0.006), c + uniform(-0.006, 0.006));
        home[i] = make_pose(0, 0, 20, 0, 0, 0);
    }

    /* switchkins starts genhexkins' first FK after loading from a zero pose, not the one
     * passed in: one call to use that up. */
    {
        EmcPose p = home[0];
        double l[6];
        gen.inv(&home[0], l, &iflags, &ff);
        gen.fwd(l, &p, &ff, &iflags);
    }

    /* IK */
    for (i = 0; i < N; i++) {
        double lg[6], lh[6];
        if (gen.inv(&poses[i], lg, &iflags, &ff) || hexa.inv(&poses[i], lh, &iflags, &ff)) {
            fprintf(stderr, "compare_kins: IK failed at pose %d\n", i);
            return 1;
        }
        for (j = 0; j < 6; j++) {
            joints[i][j] = lg[j];
            ik_max = fmax(ik_max, fabs(lg[j] - lh[j]));
        }
    }
    (void)guess_ik;
    t_gen = time_ik(&gen, &b_gen);
    t_hexa = time_ik(&hexa, &b_hexa);
    printf("IK, %d poses: max |genhexkins - hexakins| = %.3g in (limit 1e-12)\n", N, ik_max);
    printf("  ns per call, median (fastest) of 15 rounds: genhexkins %.0f (%.0f), hexakins %.0f "
           "(%.0f)\n",
           t_gen, b_gen, t_hexa, b_hexa);
    if (!(ik_max <= 1e-12)) {
        bad = 1;
    }

    for (set = 0; set < 2; set++) {
        const EmcPose *guesses = set == 0 ? near : home;
        double worst = 0.0;
        *gen.criterion = criterion;
        *hexa.criterion = criterion;
        run_fk(&gen, 1, joints, guesses, gen_out, &gs);
        run_fk(&hexa, 0, joints, guesses, hexa_out, &hs);
        for (i = 0; i < N; i++) {
            worst = fmax(worst, pose_diff(&gen_out[i], &hexa_out[i]));
        }
        t_gen = time_fk(&gen, joints, guesses, &b_gen);
        t_hexa = time_fk(&hexa, joints, guesses, &b_hexa);
        printf("FK, %d poses, guess %s, convergence-criterion %g in:\n", N, set_name[set],
               criterion);
        printf("  max |genhexkins - hexakins| = %.3g (in, deg; limit 1e-9)\n", worst);
        printf("  %-10s  %8s  %9s  %9s  %19s  %s\n", "", "failures", "mean iter", "max iter",
               "ns/call (fastest)", "max |answer - pose|");
        printf("  %-10s  %8u  %9.2f  %9u  %11.0f (%5.0f)  %.3g\n", "genhexkins", gs.failures,
               gs.mean_iter, gs.max_iter, t_gen, b_gen, gs.max_vs_true);
        printf("  %-10s  %8u  %9.2f  %9u  %11.0f (%5.0f)  %.3g\n", "hexakins", hs.failures,
               hs.mean_iter, hs.max_iter, t_hexa, b_hexa, hs.max_vs_true);
        if (gs.failures || hs.failures || !(worst <= 1e-9) || !(gs.max_vs_true <= 1e-9)) {
            bad = 1;
        }
    }

    /* At both modules' default criterion (1e-9), reported: what a config gets unchanged. */
    *gen.criterion = 1e-9;
    *hexa.criterion = 1e-9;
    run_fk(&gen, 1, joints, near, gen_out, &gs);
    run_fk(&hexa, 0, joints, near, hexa_out, &hs);
    t_gen = time_fk(&gen, joints, near, &b_gen);
    t_hexa = time_fk(&hexa, joints, near, &b_hexa);
    printf("FK at the default convergence-criterion 1e-9, guess one servo cycle away:\n");
    printf("  %-10s  %8u  %9.2f  %9u  %11.0f (%5.0f)  %.3g\n", "genhexkins", gs.failures,
           gs.mean_iter, gs.max_iter, t_gen, b_gen, gs.max_vs_true);
    printf("  %-10s  %8u  %9.2f  %9u  %11.0f (%5.0f)  %.3g\n", "hexakins", hs.failures,
           hs.mean_iter, hs.max_iter, t_hexa, b_hexa, hs.max_vs_true);
    if (gs.failures || hs.failures) {
        bad = 1;
    }
    /* switchkins type 1 (identity) and back: joints are axes, while the hexapod's pose is
     * followed for the GUI pins (genhexkins.x, hexakins.x ...) and for the switch back, whose
     * first FK starts from it, not from the pose passed in. */
    {
        double worst_gui = 0.0, worst_back;
        EmcPose pg, ph;
        int identity_ok = 1;
        *gen.criterion = criterion;
        *hexa.criterion = criterion;
        if (gen.sw(1) || hexa.sw(1) || gen.sw(3) != -1 || hexa.sw(3) != -1 || gen.sw(1) ||
            hexa.sw(1)) {
            fprintf(stderr, "compare_kins: kinematicsSwitch\n");
            bad = 1;
        }
        for (i = 0; i < 100; i++) {
            pg = home[i];
            ph = home[i];
            if (gen.fwd(joints[i], &pg, &ff, &iflags) || hexa.fwd(joints[i], &ph, &ff, &iflags) ||
                pose_diff(&pg, &ph) != 0.0 || ph.tran.x != joints[i][0] || ph.c != joints[i][5]) {
                identity_ok = 0;
            }
            worst_gui = fmax(worst_gui, fabs(*(hal_float_t *)pin("genhexkins.x") -
                                             *(hal_float_t *)pin("hexakins.x")));
            worst_gui = fmax(worst_gui, fabs(*(hal_float_t *)pin("hexakins.c") - poses[i].c));
        }
        gen.sw(0);
        hexa.sw(0);
        pg = home[0];
        ph = home[0];
        if (gen.fwd(joints[100], &pg, &ff, &iflags) || hexa.fwd(joints[100], &ph, &ff, &iflags)) {
            bad = 1;
        }
        worst_back = fmax(pose_diff(&pg, &ph), pose_diff(&ph, &poses[100]));
        printf("switchkins type 1 and back: identity %s; GUI pose max |difference| %.3g; first "
               "FK back %.3g (limit 1e-9)\n",
               identity_ok ? "equal" : "DIFFERS", worst_gui, worst_back);
        if (!identity_ok || !(worst_gui <= 1e-9) || !(worst_back <= 1e-9)) {
            bad = 1;
        }
    }

    /* The offsets (as motion.tooloffset.z drives tool-offset) and a geometry pin changed
     * after loading: the same pins set in both modules, IK and FK compared again. */
    {
        const char *prefixes[2] = {"genhexkins", "hexakins"};
        char name[64];
        double worst_ik = 0.0, worst_fk = 0.0;
        int m;
        for (m = 0; m < 2; m++) {
            snprintf(name, sizeof name, "%s.tool-offset", prefixes[m]);
            *(hal_float_t *)pin(name) = 2.5;
            snprintf(name, sizeof name, "%s.spindle-offset", prefixes[m]);
            *(hal_float_t *)pin(name) = -1.25;
            snprintf(name, sizeof name, "%s.base.0.x", prefixes[m]);
            *(hal_float_t *)pin(name) = -23.5;
            snprintf(name, sizeof name, "%s.platform.4.y", prefixes[m]);
            *(hal_float_t *)pin(name) = -6.75;
        }
        *gen.criterion = criterion;
        *hexa.criterion = criterion;
        for (i = 0; i < N; i++) {
            double lg[6], lh[6];
            EmcPose pg = near[i], ph = near[i];
            if (gen.inv(&poses[i], lg, &iflags, &ff) || hexa.inv(&poses[i], lh, &iflags, &ff)) {
                bad = 1;
                continue;
            }
            for (j = 0; j < 6; j++) {
                worst_ik = fmax(worst_ik, fabs(lg[j] - lh[j]));
            }
            if (gen.fwd(lg, &pg, &ff, &iflags) || hexa.fwd(lg, &ph, &ff, &iflags)) {
                fprintf(stderr, "compare_kins: FK failed at pose %d with the offsets\n", i);
                bad = 1;
                continue;
            }
            worst_fk = fmax(worst_fk, pose_diff(&pg, &ph));
        }
        printf("tool-offset 2.5, spindle-offset -1.25, base.0.x and platform.4.y changed:\n");
        printf("  max |genhexkins - hexakins|: IK %.3g in (limit 1e-12), FK %.3g (limit 1e-9)\n",
               worst_ik, worst_fk);
        if (!(worst_ik <= 1e-12) || !(worst_fk <= 1e-9)) {
            bad = 1;
        }
    }
    /* A geometry the core refuses (struts 0 and 1 joining the same two points): IK and FK
     * fail, with fwd-kins-fail set, until the pins are set back. */
    {
        hal_float_t *bx = pin("hexakins.base.1.x"), *px = pin("hexakins.platform.1.x");
        double keep_b = *bx, keep_p = *px, l[6];
        EmcPose p = near[0];
        int refused_ok;
        *bx = *(hal_float_t *)pin("hexakins.base.0.x");
        *(hal_float_t *)pin("hexakins.base.1.y") = *(hal_float_t *)pin("hexakins.base.0.y");
        *px = *(hal_float_t *)pin("hexakins.platform.0.x");
        fprintf(stderr, "compare_kins: a refused geometry next (its message expected):\n");
        refused_ok = hexa.inv(&poses[0], l, &iflags, &ff) != 0 &&
                     hexa.fwd(joints[0], &p, &ff, &iflags) == -1 &&
                     *(hal_bit_t *)pin("hexakins.fwd-kins-fail") &&
                     pose_diff(&p, &near[0]) == 0.0;
        *bx = keep_b;
        *(hal_float_t *)pin("hexakins.base.1.y") = 13.250;
        *px = keep_p;
        refused_ok = refused_ok && hexa.inv(&poses[0], l, &iflags, &ff) == 0;
        printf("a refused geometry: IK and FK %s, and work again once the pins are back\n",
               refused_ok ? "fail" : "DO NOT FAIL");
        if (!refused_ok) {
            bad = 1;
        }
    }

    if (argc == 5) {
        const char *params[] = {"machine", argv[4], "units", "in", NULL};
        struct kins file;
        double worst_ik = 0.0, worst_fk = 0.0;
        *(hal_float_t *)pin("genhexkins.tool-offset") = 0.0;
        *(hal_float_t *)pin("genhexkins.spindle-offset") = 0.0;
        *(hal_float_t *)pin("genhexkins.base.0.x") = -22.950;
        *(hal_float_t *)pin("genhexkins.platform.4.y") = -6.616;
        load(argv[3], "hexakins", &file, params);
        *file.criterion = criterion;
        for (i = 0; i < N; i++) {
            double lg[6], lh[6];
            EmcPose pg = near[i], ph = near[i];
            if (gen.inv(&poses[i], lg, &iflags, &ff) || file.inv(&poses[i], lh, &iflags, &ff) ||
                gen.fwd(lg, &pg, &ff, &iflags) || file.fwd(lg, &ph, &ff, &iflags)) {
                fprintf(stderr, "compare_kins: machine=: IK or FK failed at pose %d\n", i);
                bad = 1;
                continue;
            }
            for (j = 0; j < 6; j++) {
                worst_ik = fmax(worst_ik, fabs(lg[j] - lh[j]));
            }
            worst_fk = fmax(worst_fk, pose_diff(&pg, &ph));
        }
        printf("hexakins machine=%s units=in:\n", argv[4]);
        printf("  max |genhexkins - hexakins|: IK %.3g in (limit 1e-12), FK %.3g (limit 1e-9)\n",
               worst_ik, worst_fk);
        if (!(worst_ik <= 1e-12) || !(worst_fk <= 1e-9)) {
            bad = 1;
        }
    }
    printf(bad ? "compare_kins: FAILED\n" : "compare_kins: ok\n");
    return bad;
}
