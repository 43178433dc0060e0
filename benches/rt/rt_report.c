/* Real-time evidence through the C ABI (`make rt-report`): the latency distribution of each
 * per-call function a servo loop uses, on one pinned thread, with the memory locked and, when
 * the system allows it, SCHED_FIFO.
 *
 *   rt_report [CALLS [CPU]]     CALLS per kernel (default 1000000), CPU to pin (default: last)
 *
 * Each call is timed alone with clock_gettime(CLOCK_MONOTONIC) around it; its inputs change
 * every call (a 1 Hz circle of 20 mm radius and ±0.05 rad sampled at 1 kHz, so FK starts one
 * servo cycle away from its answer, as in a controller) and are computed outside the timed
 * region. The report gives p50, p99.9 and the maximum in ns, minus nothing: the timer's own
 * cost (its median, printed) is included. Every call must succeed, or the program stops with
 * the status and message: a latency figure of a failing call would mean nothing.
 *
 * Linked against libhexa_ffi.a built with `--profile rt` (panic = "abort"), the library a
 * LinuxCNC module links.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "hexa.h"

static uint64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* A servo loop sleeps between its cycles; this one sleeps 10 ms after every 10 000 calls, so
 * that under SCHED_FIFO it stays inside the kernel's real-time budget (sched_rt_runtime_us:
 * 95 % of each second by default), whose throttling would otherwise stop it for 50 ms every
 * second and show as the maximum. The sleep is outside every timed region; the call after
 * it finds cold caches, one in 10 000: too few to move the p99.9. */
static void breathe(long k) {
    if (k % 10000 == 9999) {
        struct timespec ms = {0, 10000000};
        nanosleep(&ms, NULL);
    }
}

static void check(HexaStatus s, const char *what, long call) {
    if (s != HEXA_OK) {
        char msg[512];
        hexa_last_error_message(msg, sizeof msg);
        fprintf(stderr, "rt_report: %s, call %ld: status %d: %s\n", what, call, (int)s, msg);
        exit(1);
    }
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* p50, p99.9 and max of `n` samples (sorted in place). */
static void report(const char *name, uint32_t *ns, long n, const char *note) {
    qsort(ns, (size_t)n, sizeof *ns, cmp_u32);
    long i50 = n / 2, i999 = (long)((double)n * 0.999);
    if (i999 >= n) i999 = n - 1;
    printf("| %s | %ld | %u | %u | %u | %s |\n", name, n, ns[i50], ns[i999], ns[n - 1], note);
}

/* The pose of sample k: home plus a 20 mm circle in x-z and ±0.05 rad on the angles. */
static void pose_at(const double home[6], long k, double q[6], double qd[6], double qdd[6]) {
    const double w = 2.0 * M_PI, r = 0.02, a = 0.05, t = (double)k * 1e-3;
    const double s = sin(w * t), c = cos(w * t);
    double dq[6] = {r * s, 0.005 * c, r * (1.0 - c), a * s, a * c, -a * s};
    double dqd[6] = {r * w * c, -0.005 * w * s, r * w * s, a * w * c, -a * w * s, -a * w * c};
    for (int j = 0; j < 6; j++) {
        q[j] = home[j] + dq[j];
        qd[j] = dqd[j];
        qdd[j] = -w * w * dq[j] + (j == 2 ? w * w * r : 0.0);
    }
}

int main(int argc, char **argv) {
    long calls = argc > 1 ? atol(argv[1]) : 1000000;
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    int cpu = argc > 2 ? atoi(argv[2]) : (int)(ncpu - 1);
    if (calls < 1000) {
        fprintf(stderr, "rt_report: CALLS must be at least 1000, got %ld\n", calls);
        return 2;
    }

    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    int pinned = sched_setaffinity(0, sizeof set, &set) == 0;
    int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    struct sched_param sp = {.sched_priority = 80};
    int fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;

    uint32_t *ns = malloc((size_t)calls * sizeof *ns);
    if (!ns) {
        fprintf(stderr, "rt_report: out of memory\n");
        return 1;
    }
    memset(ns, 0, (size_t)calls * sizeof *ns); /* touch every page before timing */

    HexaMachine *m = NULL;
    check(hexa_machine_ingersoll("US", &m), "hexa_machine_ingersoll", 0);
    double home[6];
    check(hexa_machine_home(m, home, 6), "hexa_machine_home", 0);
    HexaController *ct = NULL;
    double bw = 2.0 * M_PI * 5.0, zeta = 1.0;
    check(hexa_computed_torque_new(m, 1e-3, &bw, 1, &zeta, 1, HEXA_JOINTS_FRICTIONLESS, &ct),
          "hexa_computed_torque_new", 0);
    double x_rest[18];
    check(hexa_rest_state(m, x_rest, 18), "hexa_rest_state", 0);

    double q[6], qd[6], qdd[6], l[6], out[36], prev[6], f[6], x[18], xn[18], v[6], ref[24],
        meas[18];
    uint32_t it = 0;
    double res = 0.0;
    uint64_t t0, t1;

    /* The timer alone. */
    for (long k = 0; k < calls; k++) {
        t0 = now_ns();
        t1 = now_ns();
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    qsort(ns, (size_t)calls, sizeof *ns, cmp_u32);
    uint32_t timer = ns[calls / 2];

    printf("# rt_report: %ld calls per kernel on CPU %d (%s), memory %s, %s\n", calls, cpu,
           pinned ? "pinned" : "NOT pinned", locked ? "locked" : "NOT locked",
           fifo ? "SCHED_FIFO 80" : "SCHED_OTHER (SCHED_FIFO refused)");
    printf("# the US Ingersoll machine; timer (clock_gettime pair) median %u ns, included\n\n",
           timer);
    printf("| call | calls | p50 (ns) | p99.9 (ns) | max (ns) | note |\n");
    printf("|---|---|---|---|---|---|\n");

    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        t0 = now_ns();
        HexaStatus s = hexa_ik(m, q, 6, l, 6);
        t1 = now_ns();
        check(s, "hexa_ik", k);
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_ik`", ns, calls, "strut lengths + stroke check");

    uint32_t most = 0;
    pose_at(home, -1, prev, qd, qdd);
    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        check(hexa_ik(m, q, 6, l, 6), "hexa_ik", k);
        t0 = now_ns();
        HexaStatus s = hexa_fk(m, l, 6, prev, 6, 0.0, 0, out, 6, &it, &res);
        t1 = now_ns();
        check(s, "hexa_fk (one servo cycle)", k);
        memcpy(prev, out, sizeof prev);
        if (it > most) most = it;
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    char note[128];
    snprintf(note, sizeof note, "guess = last answer (1 ms before), tol 1e-10; at most %u iterations",
             most);
    report("`hexa_fk`, one servo cycle", ns, calls, note);

    most = 0;
    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        check(hexa_ik(m, q, 6, l, 6), "hexa_ik", k);
        t0 = now_ns();
        HexaStatus s = hexa_fk(m, l, 6, NULL, 0, 0.0, 0, out, 6, &it, &res);
        t1 = now_ns();
        check(s, "hexa_fk (from home)", k);
        if (it > most) most = it;
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    snprintf(note, sizeof note, "guess = home (20 mm, 0.05 rad away); at most %u iterations", most);
    report("`hexa_fk`, from home", ns, calls, note);

    /* The cap: lengths within the stroke that no pose has (struts 0, 1, 4, 5 at the top of
     * the stroke, 2 and 3 at the bottom), from home: Newton runs all 50 updates without
     * meeting the tolerance, the worst case a call can cost. */
    long capped = calls / 10;
    const double unreachable[6] = {4.2, 4.2, 2.5, 2.5, 4.2, 4.2};
    for (long k = 0; k < capped; k++) {
        memcpy(l, unreachable, sizeof l);
        t0 = now_ns();
        HexaStatus s = hexa_fk(m, l, 6, NULL, 0, 0.0, 50, out, 6, &it, &res);
        t1 = now_ns();
        if (s != HEXA_ERR_NOT_CONVERGED || it != 50) {
            fprintf(stderr, "rt_report: capped fk gave status %d after %u iterations\n", (int)s,
                    it);
            return 1;
        }
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_fk`, at its cap", ns, capped,
           "lengths no pose has: all 50 updates, HEXA_ERR_NOT_CONVERGED (the worst case)");

    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        t0 = now_ns();
        HexaStatus s = hexa_inverse_dynamics(m, q, 6, qd, 6, qdd, 6, HEXA_JOINTS_FRICTIONLESS, f, 6);
        t1 = now_ns();
        check(s, "hexa_inverse_dynamics", k);
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_inverse_dynamics`", ns, calls, "frictionless");

    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        for (int j = 0; j < 6; j++) f[j] = -900.0 + 10.0 * j + (double)(k % 7);
        t0 = now_ns();
        HexaStatus s = hexa_forward_dynamics(m, q, 6, qd, 6, f, 6, HEXA_JOINTS_FRICTIONLESS, qdd, 6);
        t1 = now_ns();
        check(s, "hexa_forward_dynamics", k);
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_forward_dynamics`", ns, calls, "frictionless");

    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        memcpy(x, q, sizeof q);
        memcpy(x + 6, qd, sizeof qd);
        memcpy(x + 12, x_rest + 12, 6 * sizeof(double));
        for (int j = 0; j < 6; j++) v[j] = 1.0 + 0.1 * j;
        t0 = now_ns();
        HexaStatus s = hexa_rk4_step(m, x, 18, v, 6, 1e-4, HEXA_JOINTS_FRICTIONLESS, xn, 18);
        t1 = now_ns();
        check(s, "hexa_rk4_step", k);
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_rk4_step`", ns, calls, "the coupled system (section 9), dt 0.1 ms");

    for (long k = 0; k < calls; k++) {
        pose_at(home, k, q, qd, qdd);
        memcpy(ref, q, sizeof q);
        memcpy(ref + 6, qd, sizeof qd);
        memcpy(ref + 12, qdd, sizeof qdd);
        memset(ref + 18, 0, 6 * sizeof(double));
        /* The measurement: the struts 1 µm off the reference's, their rates and currents. */
        check(hexa_ik(m, q, 6, meas, 6), "hexa_ik", k);
        check(hexa_strut_velocities(m, q, 6, qd, 6, meas + 6, 6), "hexa_strut_velocities", k);
        for (int j = 0; j < 6; j++) {
            meas[j] += 1e-6;
            meas[12 + j] = x_rest[12 + j];
        }
        if (k == 0) check(hexa_controller_reset(ct, 0.0, ref, 24, meas, 18), "reset", k);
        t0 = now_ns();
        HexaStatus s = hexa_controller_update(ct, (double)k * 1e-3, ref, 24, meas, 18, v, 6);
        t1 = now_ns();
        check(s, "hexa_controller_update", k);
        ns[k] = (uint32_t)(t1 - t0);
        breathe(k);
    }
    report("`hexa_controller_update`, computed torque", ns, calls,
           "warm-started FK + inverse dynamics + drives + current loop");

    hexa_controller_free(ct);
    hexa_machine_free(m);
    free(ns);
    return 0;
}
