/* The C ABI from C: every function of hexa.h against the values of the Python API, and
 * every status code provoked. Run by tests/test_ffi.py, which writes DIR/expected.txt
 * (one record a line: `name n v1 ... vn`) and the machine files DIR/desk.toml,
 * DIR/desk.json, DIR/ujoint.toml, then runs `test_hexa DIR`. Exits 1 on any difference.
 * Built with -DHEXA_TEST_HOOKS against a library with the cargo feature `test-panic`. */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hexa.h"

#define MAX_RECORDS 4096
#define MAX_VALUES 432 /* A (18 x 18) and B (18 x 6) of one linearisation */

typedef struct {
    char name[64];
    int n;
    double v[MAX_VALUES];
} Record;

static Record records[MAX_RECORDS];
static int n_records;
static int checks;
static int failures;
static const char *dir;

static void fail(const char *what, const char *detail) {
    char msg[512];
    hexa_last_error_message(msg, sizeof msg);
    printf("FAIL %s: %s (last error: %s)\n", what, detail, msg);
    failures++;
}

static void load(void) {
    char path[1024];
    snprintf(path, sizeof path, "%s/expected.txt", dir);
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("cannot open %s\n", path);
        exit(2);
    }
    while (n_records < MAX_RECORDS) {
        Record *r = &records[n_records];
        if (fscanf(f, "%63s %d", r->name, &r->n) != 2) break;
        if (r->n < 0 || r->n > MAX_VALUES) {
            printf("record %s: %d values\n", r->name, r->n);
            exit(2);
        }
        for (int k = 0; k < r->n; k++) {
            if (fscanf(f, "%lf", &r->v[k]) != 1) {
                printf("record %s: bad value %d\n", r->name, k);
                exit(2);
            }
        }
        n_records++;
    }
    fclose(f);
}

/* The record `name`, which must have `n` values. */
static const double *get(const char *name, int n) {
    for (int i = 0; i < n_records; i++) {
        if (strcmp(records[i].name, name) == 0) {
            if (records[i].n != n) {
                printf("record %s has %d values, not %d\n", name, records[i].n, n);
                exit(2);
            }
            return records[i].v;
        }
    }
    printf("no record %s\n", name);
    exit(2);
}

static const double *getf(int n, const char *fmt, const char *a, int k) {
    char name[64];
    snprintf(name, sizeof name, fmt, a, k);
    return get(name, n);
}

static char *read_file(const char *name, size_t *len) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        printf("cannot open %s\n", path);
        exit(2);
    }
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)size + 1);
    if (!buf || fread(buf, 1, (size_t)size, f) != (size_t)size) exit(2);
    buf[size] = 0;
    fclose(f);
    *len = (size_t)size;
    return buf;
}

static void ok(HexaStatus s, const char *what) {
    checks++;
    if (s != HEXA_OK) {
        char detail[64];
        snprintf(detail, sizeof detail, "status %d, expected HEXA_OK", s);
        fail(what, detail);
    }
}

/* `s` is `code`, with a message that contains `needle`. */
static void expect_after(HexaStatus s, const char *before, HexaStatus code, const char *needle,
                         const char *what) {
    checks++;
    char msg[1024];
    size_t n = hexa_last_error_message(msg, sizeof msg);
    if (s != code) {
        char detail[96];
        snprintf(detail, sizeof detail, "status %d, expected %d", s, code);
        fail(what, detail);
    } else if (n == 0 || strstr(msg, needle) == NULL) {
        printf("FAIL %s: message \"%s\" lacks \"%s\"\n", what, msg, needle);
        failures++;
    } else if (strcmp(msg, before) == 0) {
        /* A success leaves the last message alone: an unchanged one may be an earlier call's. */
        printf("FAIL %s: the call left the message \"%s\" as it was\n", what, msg);
        failures++;
    }
}

/* `call` fails with `code` and a message of its own containing `needle`: the message is
 * read before the call too, so that one left over from an earlier call does not pass. */
#define expect(call, code, needle, what)                                      \
    do {                                                                      \
        char before_[1024];                                                   \
        hexa_last_error_message(before_, sizeof before_);                     \
        HexaStatus status_ = (call);                                          \
        expect_after(status_, before_, (code), (needle), (what));             \
    } while (0)

/* |got - want| <= 1e-9 max(1, |want|), element by element. */
static void close_to(const double *got, const double *want, int n, const char *what) {
    checks++;
    for (int k = 0; k < n; k++) {
        double tol = 1e-9 * fmax(1.0, fabs(want[k]));
        if (!(fabs(got[k] - want[k]) <= tol)) {
            printf("FAIL %s[%d]: %.17g, expected %.17g\n", what, k, got[k], want[k]);
            failures++;
            return;
        }
    }
}

static HexaMachine *ingersoll(const char *joints) {
    HexaMachine *m = NULL;
    ok(hexa_machine_ingersoll(joints, &m), "hexa_machine_ingersoll");
    if (!m) exit(2);
    return m;
}

static void check_kinematics(const HexaMachine *m, const char *tag) {
    char what[128];
    double home[6], l[6], j[36], ldot[6], q[6];
    snprintf(what, sizeof what, "%s home", tag);
    ok(hexa_machine_home(m, home, 6), what);
    close_to(home, getf(6, "%s_home", tag, 0), 6, what);
    const double *qx = getf(6, "%s_q", tag, 0);
    snprintf(what, sizeof what, "%s ik", tag);
    ok(hexa_ik(m, qx, 6, l, 6), what);
    close_to(l, getf(6, "%s_l", tag, 0), 6, what);
    snprintf(what, sizeof what, "%s jacobian_inv", tag);
    ok(hexa_jacobian_inv(m, qx, 6, j, 36), what);
    close_to(j, getf(36, "%s_jinv", tag, 0), 36, what);
    snprintf(what, sizeof what, "%s strut_velocities", tag);
    ok(hexa_strut_velocities(m, qx, 6, getf(6, "%s_qd", tag, 0), 6, ldot, 6), what);
    close_to(ldot, getf(6, "%s_ldot", tag, 0), 6, what);

    /* From home, the core's defaults. */
    const double *want = getf(8, "%s_fk", tag, 0);
    uint32_t iterations = 0;
    double residual = -1.0, got[8];
    snprintf(what, sizeof what, "%s fk", tag);
    ok(hexa_fk(m, l, 6, NULL, 0, 0.0, 0, q, 6, &iterations, &residual), what);
    memcpy(got, q, sizeof q);
    got[6] = iterations;
    got[7] = residual;
    close_to(got, want, 7, what);
    checks++;
    if (!(residual >= 0.0 && residual < 1e-10)) {
        printf("FAIL %s: residual %g\n", what, residual);
        failures++;
    }
    /* From a guess, with a tolerance and a cap. */
    want = getf(14, "%s_fkg", tag, 0);
    snprintf(what, sizeof what, "%s fk from a guess", tag);
    ok(hexa_fk(m, l, 6, want, 6, 1e-12, 30, q, 6, &iterations, NULL), what);
    memcpy(got, q, sizeof q);
    got[6] = iterations;
    close_to(got, want + 6, 7, what);
}

static void check_dynamics(const HexaMachine *m, const char *tag) {
    char what[128];
    const double *s = getf(18, "%s_dyn", tag, 0);
    const double *q = s, *qd = s + 6, *qdd = s + 12;
    for (int k = 0; k < 2; k++) {
        HexaJointModel joints = k ? HEXA_JOINTS_COULOMB : HEXA_JOINTS_FRICTIONLESS;
        double f[6], a[6], xdot[18], x1[18];
        snprintf(what, sizeof what, "%s inverse_dynamics %d", tag, k);
        ok(hexa_inverse_dynamics(m, q, 6, qd, 6, qdd, 6, joints, f, 6), what);
        close_to(f, getf(6, "%s_id%d", tag, k), 6, what);
        snprintf(what, sizeof what, "%s forward_dynamics %d", tag, k);
        ok(hexa_forward_dynamics(m, q, 6, qd, 6, f, 6, joints, a, 6), what);
        close_to(a, getf(6, "%s_fd%d", tag, k), 6, what);
        const double *xv = getf(25, "%s_xv", tag, 0);
        snprintf(what, sizeof what, "%s state_derivative %d", tag, k);
        ok(hexa_state_derivative(m, xv, 18, xv + 18, 6, joints, xdot, 18), what);
        close_to(xdot, getf(18, "%s_xdot%d", tag, k), 18, what);
        snprintf(what, sizeof what, "%s rk4_step %d", tag, k);
        ok(hexa_rk4_step(m, xv, 18, xv + 18, 6, xv[24], joints, x1, 18), what);
        close_to(x1, getf(18, "%s_rk4%d", tag, k), 18, what);
        /* In place. */
        double y[18];
        memcpy(y, xv, sizeof y);
        snprintf(what, sizeof what, "%s rk4_step in place %d", tag, k);
        ok(hexa_rk4_step(m, y, 18, xv + 18, 6, xv[24], joints, y, 18), what);
        close_to(y, x1, 18, what);
    }
    /* The exact derivatives, row-major as numpy's: d/dq, d/dqd, d/dqdd (or d/dF). */
    double d[108], f[6], lin[432];
    snprintf(what, sizeof what, "%s inverse_dynamics_derivatives", tag);
    ok(hexa_inverse_dynamics_derivatives(m, q, 6, qd, 6, qdd, 6, d, 36, d + 36, 36, d + 72, 36),
       what);
    close_to(d, getf(108, "%s_idd", tag, 0), 108, what);
    ok(hexa_inverse_dynamics(m, q, 6, qd, 6, qdd, 6, HEXA_JOINTS_FRICTIONLESS, f, 6), what);
    snprintf(what, sizeof what, "%s forward_dynamics_derivatives", tag);
    ok(hexa_forward_dynamics_derivatives(m, q, 6, qd, 6, f, 6, d, 36, d + 36, 36, d + 72, 36),
       what);
    close_to(d, getf(108, "%s_fdd", tag, 0), 108, what);
    for (int k = 0; k < 2; k++) {
        HexaJointModel joints = k ? HEXA_JOINTS_COULOMB : HEXA_JOINTS_FRICTIONLESS;
        double x[18], v[6];
        memcpy(x, q, 6 * sizeof(double));
        memcpy(x + 6, qd, 6 * sizeof(double));
        for (int j = 0; j < 6; j++) {
            x[12 + j] = 2.0;
            v[j] = 3.0;
        }
        snprintf(what, sizeof what, "%s linearize %d", tag, k);
        ok(hexa_linearize(m, x, 18, v, 6, joints, lin, 324, lin + 324, 108), what);
        close_to(lin, getf(432, "%s_lin%d", tag, k), 432, what);
    }
    const double *sl = getf(21, "%s_steplimit", tag, 0);
    double got[3];
    snprintf(what, sizeof what, "%s step_limit", tag);
    ok(hexa_step_limit(m, sl, 18, NULL, 0, &got[0], &got[1], &got[2]), what);
    close_to(got, sl + 18, 3, what);
}

/* Replays Python's closed loop: the measurement of each recorded state, the reference at
 * its time, reset at the first sample, then one update a sample; the voltages must be the
 * ones Python's run commanded. */
static void replay(const HexaMachine *m, HexaController *c, const char *tag, const char *law) {
    char what[160], name[96];
    snprintf(name, sizeof name, "%s_%s", tag, law);
    double period = 0.0;
    snprintf(what, sizeof what, "%s period", name);
    ok(hexa_controller_period(c, &period), what);
    close_to(&period, getf(1, "%s_t%d", name, 1), 1, what);
    for (int k = 0; k < 10; k++) {
        double t = getf(1, "%s_t%d", name, k)[0];
        const double *ref = getf(24, "%s_ref%d", name, k);
        const double *x = getf(18, "%s_x%d", name, k);
        double meas[18], v[6];
        snprintf(what, sizeof what, "%s measurement %d", name, k);
        ok(hexa_ik(m, x, 6, meas, 6), what);
        ok(hexa_strut_velocities(m, x, 6, x + 6, 6, meas + 6, 6), what);
        memcpy(meas + 12, x + 12, 6 * sizeof(double));
        if (k == 0) {
            snprintf(what, sizeof what, "%s reset", name);
            ok(hexa_controller_reset(c, t, ref, 24, meas, 18), what);
        }
        snprintf(what, sizeof what, "%s update %d", name, k);
        ok(hexa_controller_update(c, t, ref, 24, meas, 18, v, 6), what);
        close_to(v, getf(6, "%s_v%d", name, k), 6, what);
    }
}

static void check_controllers(const HexaMachine *m, const char *tag) {
    char what[128];
    const double *d = getf(5, "%s_design", tag, 0);
    double gains[3];
    snprintf(what, sizeof what, "%s design_pid", tag);
    ok(hexa_design_pid(m, d[0], d[1], &gains[0], &gains[1], &gains[2]), what);
    close_to(gains, d + 2, 3, what);

    HexaController *c = NULL;
    const double *p = getf(5, "%s_pidm_params", tag, 0);
    ok(hexa_pid_designed(m, p[0], p[1], p[2], (HexaFeedForward)p[3], (HexaJointModel)p[4], &c),
       "hexa_pid_designed");
    replay(m, c, tag, "pidm");
    hexa_controller_free(c);

    c = NULL;
    p = getf(11, "%s_pidx_params", tag, 0);
    ok(hexa_pid_new(m, p[0], p + 1, 6, p + 7, 1, p + 8, 1, (HexaFeedForward)p[9],
                    (HexaJointModel)p[10], &c),
       "hexa_pid_new");
    replay(m, c, tag, "pidx");
    hexa_controller_free(c);

    c = NULL;
    p = getf(4, "%s_ct_params", tag, 0);
    ok(hexa_computed_torque_new(m, p[0], p + 1, 1, p + 2, 1, (HexaJointModel)p[3], &c),
       "hexa_computed_torque_new");
    replay(m, c, tag, "ct");
    hexa_controller_free(c);
}

static HexaMachine *from_file(const char *name) {
    size_t len;
    char *text = read_file(name, &len);
    HexaMachine *m = NULL;
    ok(hexa_machine_from_str(text, len, &m), name);
    free(text);
    if (!m) exit(2);
    return m;
}

static void check_errors(void) {
    HexaMachine *m = ingersoll(NULL), *none = NULL;
    double home[6], l[6], q[6], big[6], f[6], nan6[6];
    ok(hexa_machine_home(m, home, 6), "home");
    for (int k = 0; k < 6; k++) nan6[k] = NAN;

    /* The message of the last error, and its buffer. */
    expect(hexa_ik(m, nan6, 6, l, 6), HEXA_ERR_NON_FINITE, "q[0] is not finite", "NaN pose");
    char small[8];
    size_t full = hexa_last_error_message(small, sizeof small);
    checks++;
    if (full <= sizeof small || strlen(small) != sizeof small - 1) {
        printf("FAIL truncation: full %zu, copied \"%s\"\n", full, small);
        failures++;
    }
    checks++;
    if (hexa_last_error_message(NULL, 0) != full) {
        printf("FAIL hexa_last_error_message(NULL, 0)\n");
        failures++;
    }
    /* A success leaves it; an output is not written on failure. */
    ok(hexa_ik(m, home, 6, l, 6), "ik at home");
    checks++;
    if (hexa_last_error_message(NULL, 0) != full) {
        printf("FAIL a success changed the last error\n");
        failures++;
    }
    double untouched[6] = {7, 7, 7, 7, 7, 7};
    hexa_ik(m, nan6, 6, untouched, 6);
    checks++;
    if (untouched[0] != 7 || untouched[5] != 7) {
        printf("FAIL an output was written on failure\n");
        failures++;
    }

    double infq[6];
    memcpy(infq, home, sizeof home);
    infq[3] = INFINITY;
    expect(hexa_jacobian_inv(m, infq, 6, (double[36]){0}, 36), HEXA_ERR_NON_FINITE, "q[3]",
           "inf pose");
    expect(hexa_fk(m, nan6, 6, NULL, 0, 0, 0, q, 6, NULL, NULL), HEXA_ERR_NON_FINITE, "l[0]",
           "NaN lengths");
    double xv[18] = {0};
    memcpy(xv, home, sizeof home);
    xv[13] = NAN;
    expect(hexa_rk4_step(m, xv, 18, (double[6]){0}, 6, 1e-3, 0, xv, 18), HEXA_ERR_NON_FINITE,
           "x[13]", "NaN state");
    xv[13] = 0.0;
    xv[7] = NAN;
    expect(hexa_step_limit(m, xv, 18, NULL, 0, &f[0], NULL, NULL), HEXA_ERR_NON_FINITE, "x[7]",
           "NaN state, step limit");

    memcpy(big, home, sizeof home);
    big[0] += 3.0;
    expect(hexa_ik(m, big, 6, l, 6), HEXA_ERR_STRUT_OUT_OF_RANGE, "outside the stroke",
           "far pose");
    expect(hexa_ik(m, get("err_degenerate_q", 6), 6, l, 6), HEXA_ERR_DEGENERATE_STRUT,
           "strut 0", "zero-length strut");
    expect(hexa_forward_dynamics(m, get("err_singular_q", 6), 6, (double[6]){1, 1, 1, 1, 1, 1},
                                 6, (double[6]){1, 1, 1, 1, 1, 1}, 6, HEXA_JOINTS_FRICTIONLESS,
                                 f, 6),
           HEXA_ERR_SINGULAR, "singular", "singular angles");
    HexaMachine *mu = from_file("ujoint.toml");
    expect(hexa_inverse_dynamics(mu, home, 6, (double[6]){0}, 6, (double[6]){0}, 6, 0, f, 6),
           HEXA_ERR_U_JOINT_SINGULAR, "strut 0", "U axis along its strut");
    hexa_machine_free(mu);

    /* Not converged: iterations and residual are written, q is not. */
    ok(hexa_ik(m, home, 6, l, 6), "ik");
    double guess[6];
    memcpy(guess, home, sizeof home);
    guess[0] += 0.05;
    uint32_t iterations = 0;
    double residual = -1, qq[6] = {7, 7, 7, 7, 7, 7};
    expect(hexa_fk(m, l, 6, guess, 6, 1e-15, 1, qq, 6, &iterations, &residual),
           HEXA_ERR_NOT_CONVERGED, "not converged after 1 iterations", "fk capped");
    checks++;
    if (iterations != 1 || !(residual > 1e-15) || qq[0] != 7) {
        printf("FAIL fk not converged: iterations %u residual %g q[0] %g\n", iterations,
               residual, qq[0]);
        failures++;
    }

    double fast[6] = {1e200, 1e200, 1e200, 1e200, 1e200, 1e200};
    expect(hexa_inverse_dynamics(m, home, 6, fast, 6, (double[6]){0}, 6, 0, f, 6),
           HEXA_ERR_NON_FINITE_RESULT, "not finite", "huge rates");

    expect(hexa_inverse_dynamics(m, home, 6, home, 6, home, 6, 7, f, 6),
           HEXA_ERR_INVALID_ARGUMENT, "joints", "joint model 7");
    expect(hexa_fk(m, l, 6, NULL, 0, NAN, 0, q, 6, NULL, NULL), HEXA_ERR_INVALID_ARGUMENT,
           "tol", "NaN tolerance");
    expect(hexa_fk(m, l, 6, NULL, 0, -1e-10, 0, q, 6, NULL, NULL), HEXA_ERR_INVALID_ARGUMENT,
           "tol: must be a positive finite number, got -0.0000000001", "negative tolerance");
    expect(hexa_rk4_step(m, xv, 18, (double[6]){0}, 6, -1.0, 0, xv, 18),
           HEXA_ERR_INVALID_ARGUMENT, "dt", "negative dt");
    HexaController *c = NULL;
    expect(hexa_pid_designed(m, 1e-3, 60, 0.7, HEXA_FEEDFORWARD_NONE, HEXA_JOINTS_COULOMB, &c),
           HEXA_ERR_INVALID_ARGUMENT, "HEXA_FEEDFORWARD_MODEL only", "friction without model");
    expect(hexa_pid_designed(m, 1e-3, 60, 0.7, 9, 0, &c), HEXA_ERR_INVALID_ARGUMENT,
           "feedforward", "feed-forward 9");
    expect(hexa_pid_designed(m, -1e-3, 60, 0.7, 0, 0, &c), HEXA_ERR_INVALID_ARGUMENT, "period",
           "negative period");
    expect(hexa_machine_ingersoll("UU", &none), HEXA_ERR_INVALID_ARGUMENT, "joints",
           "joints UU");
    expect(hexa_machine_example("nosuch", &none), HEXA_ERR_INVALID_ARGUMENT, "desk",
           "unknown example");

    /* A kinematics-only machine from arrays. */
    const double *g = get("arrays_geometry", 38);
    HexaMachine *ka = NULL;
    ok(hexa_machine_from_arrays(g, 18, g + 18, 18, g[36], g[37], NULL, "xyz", &ka),
       "from arrays");
    double kh[6];
    ok(hexa_machine_home(ka, kh, 6), "arrays home");
    expect(hexa_inverse_dynamics(ka, kh, 6, (double[6]){0}, 6, (double[6]){0}, 6, 0, f, 6),
           HEXA_ERR_MISSING_TABLE, "mass properties", "ID without mass");
    expect(hexa_pid_designed(ka, 1e-3, 60, 0.7, 0, 0, &c), HEXA_ERR_MISSING_TABLE, "[actuator]",
           "PID without actuator");
    /* Every optional argument given: the U-joint machine, Y up, its own home. */
    const double *u = get("arrays_us", 65);
    HexaMachine *mus = NULL;
    ok(hexa_machine_from_arrays_ex(u, 18, u + 18, 18, u[63], u[64], "US", "ZXZ", u + 36, 18,
                                   u + 54, 3, u + 57, 6, &mus),
       "from arrays, every argument");
    if (mus) {
        double uh[6], ul[6];
        ok(hexa_machine_home(mus, uh, 6), "arrays US home");
        close_to(uh, u + 57, 6, "arrays US home");
        ok(hexa_ik(mus, get("ingersollUS_q", 6), 6, ul, 6), "arrays US ik");
        close_to(ul, get("ingersollUS_l", 6), 6, "arrays US ik");
        hexa_machine_free(mus);
    }
    expect(hexa_machine_from_arrays_ex(u, 18, u + 18, 18, u[63], u[64], "US", "ZXZ", u + 36, 17,
                                       u + 54, 3, u + 57, 6, &none),
           HEXA_ERR_LENGTH, "u_axes_len", "u_axes of 17");
    expect(hexa_machine_from_arrays_ex(u, 18, u + 18, 18, u[63], u[64], "US", "ZXZ", u + 36, 18,
                                       u + 54, 2, u + 57, 6, &none),
           HEXA_ERR_LENGTH, "gravity_len", "gravity of 2");
    double d36[3][36], zero6[6] = {0}, x18[18] = {0}, a324[324], b108[108];
    expect(hexa_inverse_dynamics_derivatives(ka, kh, 6, zero6, 6, zero6, 6, d36[0], 36, d36[1],
                                             36, d36[2], 36),
           HEXA_ERR_MISSING_TABLE, "inverse_dynamics_derivatives", "ID derivatives without mass");
    memcpy(x18, kh, sizeof kh);
    expect(hexa_linearize(ka, x18, 18, zero6, 6, 0, a324, 324, b108, 108),
           HEXA_ERR_MISSING_TABLE, "linearize", "linearize without mass");
    expect(hexa_machine_from_arrays(g, 18, g + 18, 18, g[36], g[37], "US", "xyz", &none),
           HEXA_ERR_MACHINE_FILE, "struts.u_axes", "US without axes");
    expect(hexa_machine_from_arrays(g, 18, g + 18, 18, g[37], g[36], NULL, NULL, &none),
           HEXA_ERR_MACHINE_FILE, "length_m", "stroke reversed");
    expect(hexa_machine_from_arrays(g, 18, g + 18, 18, g[36], g[37], NULL, "xyx y", &none),
           HEXA_ERR_MACHINE_FILE, "orientation", "bad orientation");
    hexa_machine_free(ka);

#ifdef HEXA_TEST_HOOKS
    expect(hexa_test_interrupted(), HEXA_ERR_INTERRUPTED, "interrupted", "interrupted");
    expect(hexa_test_panic(), HEXA_ERR_PANIC, "injected by hexa_test_panic", "panic");
    /* The library is still usable after a panic. */
    ok(hexa_ik(m, home, 6, l, 6), "ik after a panic");
#else
#error "test_hexa.c needs -DHEXA_TEST_HOOKS and the library's feature test-panic"
#endif

    /* The derivatives: bad lengths, NULL outputs, NaN inputs, a singular pose, friction
     * inside its slip band (at rest). */
    {
        double d[3][36], a[324], b[108], xr[18];
        expect(hexa_inverse_dynamics_derivatives(m, home, 6, home, 6, home, 6, d[0], 36, d[1], 35,
                                                 d[2], 36),
               HEXA_ERR_LENGTH, "d_qd_len: expected 36, got 35", "ID derivatives d_qd_len 35");
        expect(hexa_inverse_dynamics_derivatives(m, home, 6, home, 6, home, 6, d[0], 36, d[1], 36,
                                                 NULL, 36),
               HEXA_ERR_NULL_POINTER, "d_qdd: NULL pointer", "ID derivatives NULL d_qdd");
        expect(hexa_inverse_dynamics_derivatives(m, home, 6, nan6, 6, home, 6, d[0], 36, d[1], 36,
                                                 d[2], 36),
               HEXA_ERR_NON_FINITE, "qd[0]", "ID derivatives NaN rates");
        expect(hexa_forward_dynamics_derivatives(m, get("err_singular_q", 6), 6,
                                                 (double[6]){1, 1, 1, 1, 1, 1}, 6,
                                                 (double[6]){1, 1, 1, 1, 1, 1}, 6, d[0], 36,
                                                 d[1], 36, d[2], 36),
               HEXA_ERR_SINGULAR, "singular", "FD derivatives at singular angles");
        expect(hexa_forward_dynamics_derivatives(m, home, 6, home, 6, nan6, 6, d[0], 36, d[1], 36,
                                                 d[2], 36),
               HEXA_ERR_NON_FINITE, "F[0]", "FD derivatives NaN force");
        ok(hexa_rest_state(m, xr, 18), "rest state");
        expect(hexa_linearize(m, xr, 18, (double[6]){0}, 6, HEXA_JOINTS_COULOMB, a, 324, b, 108),
               HEXA_ERR_INVALID_ARGUMENT, "slip band", "linearize with friction at rest");
        expect(hexa_linearize(m, xr, 18, (double[6]){0}, 6, 0, a, 323, b, 108), HEXA_ERR_LENGTH,
               "a_len: expected 324, got 323", "linearize a_len 323");
        expect(hexa_linearize(m, xr, 18, (double[6]){0}, 6, 0, a, 324, NULL, 108),
               HEXA_ERR_NULL_POINTER, "b: NULL pointer", "linearize NULL b");
        xr[14] = NAN;
        expect(hexa_linearize(m, xr, 18, (double[6]){0}, 6, 0, a, 324, b, 108),
               HEXA_ERR_NON_FINITE, "x[14]", "linearize NaN current");
    }

    const char *bad_toml = "name = \"x\"\ngravity = [0, 0, -9.81]\n";
    expect(hexa_machine_from_str(bad_toml, strlen(bad_toml), &none), HEXA_ERR_MACHINE_FILE,
           "platform", "TOML without platform");
    const char *bad_json = "  {\"name\": 3}";
    expect(hexa_machine_from_str(bad_json, strlen(bad_json), &none), HEXA_ERR_MACHINE_FILE,
           "name", "JSON with a number for a name");
    const char *not_utf8 = "name = \"\xff\"";
    expect(hexa_machine_from_str(not_utf8, strlen(not_utf8), &none), HEXA_ERR_UTF8, "UTF-8",
           "bytes that are not UTF-8");
    expect(hexa_machine_ingersoll("S\xff", &none), HEXA_ERR_UTF8, "joints", "joints not UTF-8");
    checks++;
    if (none != NULL) {
        printf("FAIL a failed constructor wrote its handle\n");
        failures++;
    }

    expect(hexa_ik(NULL, home, 6, l, 6), HEXA_ERR_NULL_POINTER, "m:", "NULL machine");
    expect(hexa_ik(m, NULL, 6, l, 6), HEXA_ERR_NULL_POINTER, "q:", "NULL q");
    expect(hexa_ik(m, home, 6, NULL, 6), HEXA_ERR_NULL_POINTER, "l:", "NULL l");
    expect(hexa_fk(m, l, 6, NULL, 3, 0, 0, q, 6, NULL, NULL), HEXA_ERR_NULL_POINTER, "guess",
           "NULL guess with a length");
    expect(hexa_machine_from_str(NULL, 0, &none), HEXA_ERR_NULL_POINTER, "text", "NULL text");
    expect(hexa_machine_ingersoll(NULL, NULL), HEXA_ERR_NULL_POINTER, "out", "NULL out");
    expect(hexa_controller_update(NULL, 0, home, 24, home, 18, f, 6), HEXA_ERR_NULL_POINTER,
           "c:", "NULL controller");

    expect(hexa_ik(m, home, 5, l, 6), HEXA_ERR_LENGTH, "q_len: expected 6, got 5", "q_len 5");
    expect(hexa_ik(m, home, 6, l, 7), HEXA_ERR_LENGTH, "l_len", "l_len 7");
    expect(hexa_jacobian_inv(m, home, 6, (double[36]){0}, 35), HEXA_ERR_LENGTH, "j_len",
           "j_len 35");
    expect(hexa_computed_torque_new(m, 1e-3, home, 3, NULL, 0, 0, &c), HEXA_ERR_LENGTH,
           "bandwidth_len: expected 1", "bandwidth of 3");

    char name[16];
    size_t needed = 0;
    expect(hexa_machine_name(m, name, 4, &needed), HEXA_ERR_BUFFER, "needs 10 bytes",
           "name into 4 bytes");
    checks++;
    if (needed != 9) {
        printf("FAIL needed %zu\n", needed);
        failures++;
    }
    ok(hexa_machine_name(m, name, sizeof name, NULL), "name");
    checks++;
    if (strcmp(name, "ingersoll") != 0) {
        printf("FAIL name \"%s\"\n", name);
        failures++;
    }
    double lo = 0, hi = 0;
    ok(hexa_machine_stroke(m, &lo, &hi), "stroke");
    checks++;
    if (lo != 2.5 || hi != 4.2) {
        printf("FAIL stroke %g %g\n", lo, hi);
        failures++;
    }
    hexa_machine_free(NULL);
    hexa_controller_free(NULL);
    hexa_machine_free(m);
}

/* A machine written by hexa_machine_to_toml reads back the same. */
static void check_round_trip(const HexaMachine *m, const char *tag) {
    size_t needed = 0;
    expect(hexa_machine_to_toml(m, NULL, 0, &needed), HEXA_ERR_BUFFER, "bytes", "size query");
    char *text = malloc(needed + 1);
    if (!text) exit(2);
    ok(hexa_machine_to_toml(m, text, needed + 1, NULL), "to_toml");
    HexaMachine *back = NULL;
    ok(hexa_machine_from_str(text, needed, &back), "from_str of to_toml");
    free(text);
    if (!back) exit(2);
    check_kinematics(back, tag);
    hexa_machine_free(back);
}

int main(int argc, char **argv) {
    if (argc != 2) {
        printf("usage: test_hexa DIR\n");
        return 2;
    }
    dir = argv[1];
    load();
    const char *joints[3] = {"SS", "US", "SU"};
    for (int k = 0; k < 3; k++) {
        char tag[32];
        snprintf(tag, sizeof tag, "ingersoll%s", joints[k]);
        HexaMachine *m = ingersoll(joints[k]);
        check_kinematics(m, tag);
        check_dynamics(m, tag);
        if (k == 0) {
            check_controllers(m, tag);
            check_round_trip(m, tag);
        }
        hexa_machine_free(m);
    }
    HexaMachine *desk = NULL;
    ok(hexa_machine_example("desk", &desk), "example desk");
    if (!desk) return 2;
    check_kinematics(desk, "desk");
    check_dynamics(desk, "desk");
    check_controllers(desk, "desk");
    hexa_machine_free(desk);
    const char *files[2] = {"desk.toml", "desk.json"};
    for (int k = 0; k < 2; k++) {
        HexaMachine *m = from_file(files[k]);
        check_kinematics(m, "desk");
        check_dynamics(m, "desk");
        hexa_machine_free(m);
    }
    const double *g = get("arrays_geometry", 38);
    HexaMachine *a = NULL;
    ok(hexa_machine_from_arrays(g, 18, g + 18, 18, g[36], g[37], "SS", "xyz", &a), "arrays");
    if (!a) return 2;
    check_kinematics(a, "arrays");
    /* The same geometry with the desk's tables is the desk: its dynamics and controllers. */
    const double *tm = get("desk_mass", 21), *ta = get("desk_actuator", 12);
    const double *tf = get("desk_friction", 5);
    HexaMass mass = {tm[0], {tm[1], tm[2], tm[3]}, {0}, tm[13], tm[14], tm[15], tm[16],
                     tm[17], tm[18], tm[19], tm[20]};
    memcpy(mass.platform_inertia, tm + 4, sizeof mass.platform_inertia);
    HexaActuator act = {ta[0], ta[1], ta[2], ta[3], ta[4],  ta[5],
                        ta[6], ta[7], ta[8], ta[9], ta[10], ta[11]};
    HexaFriction fr = {tf[0], tf[1], tf[2], tf[3], (uint32_t)tf[4]};
    HexaMachine *full = NULL;
    ok(hexa_machine_with_tables(a, &mass, &act, &fr, &full), "with tables");
    if (!full) return 2;
    check_kinematics(full, "arrays");
    check_dynamics(full, "desk");
    check_controllers(full, "desk");
    hexa_machine_free(full);
    /* A machine whose file is in mm: NULL tables keep its own, SI tables are SI, and
     * nothing is scaled twice. */
    HexaMachine *mm = from_file("desk_mm.json"), *kept = NULL, *mm_tables = NULL;
    check_kinematics(mm, "desk");
    ok(hexa_machine_with_tables(mm, NULL, NULL, NULL, &kept), "mm machine, no tables");
    if (!kept) return 2;
    check_kinematics(kept, "desk");
    check_dynamics(kept, "desk");
    ok(hexa_machine_with_tables(mm, &mass, &act, &fr, &mm_tables), "mm machine, SI tables");
    if (!mm_tables) return 2;
    check_dynamics(mm_tables, "desk");
    hexa_machine_free(kept);
    hexa_machine_free(mm_tables);
    hexa_machine_free(mm);
    /* The amplifier's limits reach the machine when they are not 0. */
    HexaActuator limited = act;
    limited.voltage_max = 24.0;
    limited.current_max = 3.5;
    HexaMachine *lim = NULL;
    ok(hexa_machine_with_tables(a, &mass, &limited, NULL, &lim), "limited amplifier");
    if (!lim) return 2;
    char toml[8192];
    ok(hexa_machine_to_toml(lim, toml, sizeof toml, NULL), "to_toml of the limited machine");
    checks++;
    if (!strstr(toml, "voltage_max = 24.0") || !strstr(toml, "current_max = 3.5") ||
        strstr(toml, "[friction]")) {
        printf("FAIL the limited machine's file:\n%s\n", toml);
        failures++;
    }
    hexa_machine_free(lim);
    /* Tables one at a time: each adds what it is needed for, and nothing else. */
    HexaMachine *massed = NULL, *none = NULL;
    ok(hexa_machine_with_tables(a, &mass, NULL, NULL, &massed), "mass only");
    double h[6], f6[6];
    ok(hexa_machine_home(massed, h, 6), "home of the massed machine");
    ok(hexa_inverse_dynamics(massed, h, 6, (double[6]){0}, 6, (double[6]){0}, 6,
                             HEXA_JOINTS_FRICTIONLESS, f6, 6),
       "ID with mass only");
    expect(hexa_inverse_dynamics(massed, h, 6, (double[6]){0}, 6, (double[6]){0}, 6,
                                 HEXA_JOINTS_COULOMB, f6, 6),
           HEXA_ERR_MISSING_TABLE, "[friction]", "joint friction without [friction]");
    HexaController *no_controller = NULL;
    expect(hexa_pid_designed(massed, 1e-3, 60, 0.7, 0, 0, &no_controller),
           HEXA_ERR_MISSING_TABLE, "[actuator]", "PID with mass only");
    hexa_machine_free(massed);
    /* Each table's values go through the machine file's checks, named by their key. */
    HexaMass bad_mass = mass;
    bad_mass.platform_mass = -1.0;
    expect(hexa_machine_with_tables(a, &bad_mass, NULL, NULL, &none), HEXA_ERR_MACHINE_FILE,
           "platform.mass", "negative platform mass");
    bad_mass = mass;
    bad_mass.part2_inertia_normal = NAN;
    expect(hexa_machine_with_tables(a, &bad_mass, NULL, NULL, &none), HEXA_ERR_MACHINE_FILE,
           "struts.part2.inertia_normal", "NaN part inertia");
    HexaActuator bad_act = act;
    bad_act.resistance = 0.0;
    expect(hexa_machine_with_tables(a, NULL, &bad_act, NULL, &none), HEXA_ERR_MACHINE_FILE,
           "actuator.resistance", "zero resistance");
    bad_act = act;
    bad_act.voltage_max = -5.0;
    expect(hexa_machine_with_tables(a, NULL, &bad_act, NULL, &none), HEXA_ERR_MACHINE_FILE,
           "actuator.voltage_max", "negative voltage limit");
    HexaFriction bad_fr = fr;
    bad_fr.max_iterations = 0;
    expect(hexa_machine_with_tables(a, NULL, NULL, &bad_fr, &none), HEXA_ERR_MACHINE_FILE,
           "friction.max_iterations", "no friction iterations");
    bad_fr = fr;
    bad_fr.slip_band = 0.0;
    expect(hexa_machine_with_tables(a, NULL, NULL, &bad_fr, &none), HEXA_ERR_MACHINE_FILE,
           "friction.slip_band", "zero slip band");
    checks++;
    if (HEXA_FRICTION_SLIP_BAND != 1e-3 || HEXA_FRICTION_TOLERANCE != 1e-10 ||
        HEXA_FRICTION_MAX_ITERATIONS != 50) {
        printf("FAIL the friction defaults are not the machine file's\n");
        failures++;
    }
    expect(hexa_machine_with_tables(NULL, &mass, NULL, NULL, &none), HEXA_ERR_NULL_POINTER,
           "m:", "tables on a NULL machine");
    expect(hexa_machine_with_tables(a, &mass, NULL, NULL, NULL), HEXA_ERR_NULL_POINTER, "out",
           "tables without out");
    checks++;
    if (none != NULL) {
        printf("FAIL a failed hexa_machine_with_tables wrote its handle\n");
        failures++;
    }
    hexa_machine_free(a);
    check_errors();
    if (failures) {
        printf("test_hexa: %d of %d checks FAILED\n", failures, checks);
        return 1;
    }
    printf("test_hexa: all %d checks passed\n", checks);
    return 0;
}
