// SPDX-License-Identifier: GPL-2.0-or-later
/*
 * hexakins: a LinuxCNC kinematics module for Stewart-platform hexapods, a drop-in for
 * genhexkins (LinuxCNC 2.9) whose kinematics come from hexapod's Rust core through its
 * C ABI (crates/hexa-ffi, hexa.h).
 *
 * Copyright (C) 2026 the hexapod authors.
 *
 * This program is free software; you can redistribute it and/or modify it under the terms
 * of the GNU General Public License as published by the Free Software Foundation; either
 * version 2 of the License, or (at your option) any later version. It is distributed in
 * the hope that it will be useful, but WITHOUT ANY WARRANTY; without even the implied
 * warranty of MERCHANTABILITY or FITNESS FOR A PARTICULAR PURPOSE. See the GNU General
 * Public License for more details (integrations/linuxcnc/LICENSE).
 *
 * The interface is genhexkins' under the prefix "hexakins": the same HAL pins with the same
 * types, directions and defaults, genhexkins' default geometry, its conventions (X Y Z in
 * machine units, A B C in degrees, R = Rz(C) Ry(B) Rx(A), joints = strut lengths) and its
 * switchkins types (0 = hexapod, 1 and 2 = identity). See docs/linuxcnc.md.
 */

#include "rtapi.h"
#include "rtapi_app.h"
#include "rtapi_math.h"
#include "rtapi_string.h"
#include "hal.h"
#include "kinematics.h"

#include <stdio.h>
#include <stdlib.h>

#include "hexa.h"

MODULE_LICENSE("GPL");

#define NUM_STRUTS 6
#define PREFIX "hexakins"

/* genhexkins.h's DEFAULT_BASE_N_* and DEFAULT_PLATFORM_N_* (LinuxCNC 2.9): a 6-3 design in
 * which base joints 0 and 5, 1 and 2, 3 and 4 coincide. */
static const double default_base[NUM_STRUTS][3] = {
    {-22.950, 13.250, 0.0}, {22.950, 13.250, 0.0}, {22.950, 13.250, 0.0},
    {0.000, -26.500, 0.0},  {0.000, -26.500, 0.0}, {-22.950, 13.250, 0.0},
};
static const double default_platform[NUM_STRUTS][3] = {
    {-1.000, 11.500, 0.0}, {1.000, 11.500, 0.0},   {10.459, -4.884, 0.0},
    {9.459, -6.616, 0.0},  {-9.459, -6.616, 0.0},  {-10.459, -4.884, 0.0},
};

/* genhexkins has no stroke; the core checks one, so it gets one no real strut leaves. The
 * INI's [JOINT_N] MIN_LIMIT and MAX_LIMIT remain the machine's soft limits. */
#define STROKE_MIN 1e-9
#define STROKE_MAX 1e9

static char *machine = NULL;
RTAPI_MP_STRING(machine, "machine file (TOML or JSON, orientation = \"xyz\") instead of the "
                         "base.N and platform.N pins");
static char *units = "in";
RTAPI_MP_STRING(units, "LinuxCNC's linear unit with machine=: in or mm");

static struct haldata {
    hal_float_t *base[NUM_STRUTS][3];
    hal_float_t *platform[NUM_STRUTS][3];
    hal_u32_t *last_iter;
    hal_u32_t *max_iter;
    hal_u32_t *iter_limit;
    hal_float_t *max_error;
    hal_float_t *conv_criterion;
    hal_float_t *tool_offset;
    hal_float_t *spindle_offset;
    hal_bit_t *fwd_kins_fail;
    hal_bit_t *kinstype_is[3];
    /* The platform's pose for a GUI (vismach's hexagui): hexakins.x .. .c as genhexkins.x ..
     * .c, and switchkins' skgui.x .. .c; input pins written by the module, as genhexkins'. */
    hal_float_t *gui[6];
    hal_float_t *skgui[6];
} *hd;

static int comp_id = -1;

/* The machine the kinematics use, and the 36 pin values it was built from (pins mode). */
static HexaMachine *mach = NULL;
static double built_base[3 * NUM_STRUTS], built_platform[3 * NUM_STRUTS];
/* The pin values of the last geometry the core refused: not retried (nor reported) again
 * until a pin changes. */
static double refused_base[3 * NUM_STRUTS], refused_platform[3 * NUM_STRUTS];
static int refused = 0;
/* Machine units per core length unit: 1 for the pins (the core is unit-agnostic), the
 * metres of one LinuxCNC unit with machine= (a machine file is read into SI). */
static double unit = 1.0;

/* switchkins, as genhexkins 2.9: type 0 is the hexapod, 1 and 2 identity. */
static int switchkins_type = 0;
static int use_lastpose = 0;
static EmcPose lastpose;

static void report(const char *what)
{
    char msg[512];
    hexa_last_error_message(msg, sizeof msg);
    rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": %s: %s\n", what, msg);
}

/* Rebuilds the machine when a base or platform pin changed since it was built (an
 * allocation: at start-up after the setp lines, and when a pin is changed later). */
static int sync_geometry(void)
{
    double b[3 * NUM_STRUTS], a[3 * NUM_STRUTS];
    HexaMachine *fresh = NULL;
    HexaStatus st;
    int i, k;

    if (machine && machine[0]) {
        return mach ? 0 : -1;
    }
    for (i = 0; i < NUM_STRUTS; i++) {
        for (k = 0; k < 3; k++) {
            b[3 * i + k] = *hd->base[i][k];
            a[3 * i + k] = *hd->platform[i][k];
        }
    }
    if (mach && !memcmp(b, built_base, sizeof b) && !memcmp(a, built_platform, sizeof a)) {
        return 0;
    }
    if (refused && !memcmp(b, refused_base, sizeof b) && !memcmp(a, refused_platform, sizeof a)) {
        return -1;
    }
    st = hexa_machine_from_arrays(b, 3 * NUM_STRUTS, a, 3 * NUM_STRUTS, STROKE_MIN, STROKE_MAX,
                                  "SS", "xyz", &fresh);
    if (st != HEXA_OK) {
        report("base.N / platform.N pins: geometry refused");
        memcpy(refused_base, b, sizeof b);
        memcpy(refused_platform, a, sizeof a);
        refused = 1;
        return -1;
    }
    refused = 0;
    if (mach) {
        hexa_machine_free(mach);
    }
    mach = fresh;
    memcpy(built_base, b, sizeof b);
    memcpy(built_platform, a, sizeof a);
    return 0;
}

/* genhexkins adds spindle-offset + tool-offset t to the z of every base and platform joint:
 * |R (a + t e_z) + x - (b + t e_z)| = |R a + (x + t (R e_z - e_z)) - b|. So the offsets are a
 * shift of the position, s = t (R e_z - e_z), with R e_z the third column of
 * Rz(C) Ry(B) Rx(A), and the machine is not rebuilt when the tool changes. */
static void offset_shift(double t, double ra, double rb, double rc, double s[3])
{
    double sa = sin(ra), ca = cos(ra), sb = sin(rb), cb = cos(rb), sc = sin(rc), cc = cos(rc);
    s[0] = t * (cc * sb * ca + sc * sa);
    s[1] = t * (sc * sb * ca - cc * sa);
    s[2] = t * (cb * ca - 1.0);
}

static double total_offset(void)
{
    return *hd->spindle_offset + *hd->tool_offset;
}

/* The core's pose (position in its length unit, angles in rad) of a LinuxCNC pose. */
static void core_pose(const EmcPose *pos, double t, double q[6])
{
    double s[3] = {0.0, 0.0, 0.0};
    q[3] = pos->a * PM_PI / 180.0;
    q[4] = pos->b * PM_PI / 180.0;
    q[5] = pos->c * PM_PI / 180.0;
    if (t != 0.0) {
        offset_shift(t, q[3], q[4], q[5], s);
    }
    q[0] = (pos->tran.x + s[0]) * unit;
    q[1] = (pos->tran.y + s[1]) * unit;
    q[2] = (pos->tran.z + s[2]) * unit;
}

static int hexaKinematicsInverse(const EmcPose *pos, double *joints)
{
    double q[6], l[NUM_STRUTS];
    int i;

    if (sync_geometry()) {
        return -1;
    }
    core_pose(pos, total_offset(), q);
    if (hexa_ik(mach, q, 6, l, NUM_STRUTS) != HEXA_OK) {
        return -1;
    }
    for (i = 0; i < NUM_STRUTS; i++) {
        joints[i] = l[i] / unit;
    }
    return 0;
}

/* Forward kinematics from the pose motion passes in (its last answer, or the last feedback):
 * Newton in the core. genhexkins' return codes: -1 bad input or a singular Jacobian, -2 the
 * error above max-error, -5 no convergence within limit-iterations. */
static int hexaKinematicsForward(const double *joints, EmcPose *pos)
{
    double t = total_offset(), guess[6], l[NUM_STRUTS], lg[NUM_STRUTS], q[6], s[3];
    double err = 0.0, residual = 0.0, crit = *hd->conv_criterion;
    uint32_t iterations = 0, limit = *hd->iter_limit;
    HexaStatus st;
    int i;

    if (sync_geometry()) {
        *hd->fwd_kins_fail = 1;
        return -1;
    }
    for (i = 0; i < NUM_STRUTS; i++) {
        if (!(joints[i] > 0.0)) {
            return -1;
        }
        l[i] = joints[i] * unit;
    }
    core_pose(pos, t, guess);
    /* genhexkins gives up when the strut errors (summed) exceed max-error: the guess's first. */
    if (hexa_ik(mach, guess, 6, lg, NUM_STRUTS) != HEXA_OK) {
        *hd->fwd_kins_fail = 1;
        return -1;
    }
    for (i = 0; i < NUM_STRUTS; i++) {
        err += fabs(lg[i] - l[i]) / unit;
    }
    if (!(err <= *hd->max_error)) {
        *hd->fwd_kins_fail = 1;
        return -2;
    }
    /* The core stops on the 2-norm of the strut errors, genhexkins on each: a 2-norm below
     * the criterion puts every strut below it. limit-iterations 0 allows no update, and a
     * criterion <= 0 is never met: genhexkins then fails with -5 too. */
    if (limit == 0 || !(crit > 0.0)) {
        *hd->fwd_kins_fail = 1;
        return -5;
    }
    if (limit > 10000) {
        limit = 10000;
    }
    st = hexa_fk(mach, l, NUM_STRUTS, guess, 6, crit * unit, limit, q, 6, &iterations,
                 &residual);
    if (st != HEXA_OK) {
        *hd->fwd_kins_fail = 1;
        if (st == HEXA_ERR_NOT_CONVERGED) {
            /* The 2-norm is at most the sum genhexkins compares with max-error. */
            return residual / unit > *hd->max_error ? -2 : -5;
        }
        return -1;
    }
    if (t != 0.0) {
        offset_shift(t, q[3], q[4], q[5], s);
    } else {
        s[0] = s[1] = s[2] = 0.0;
    }
    pos->tran.x = q[0] / unit - s[0];
    pos->tran.y = q[1] / unit - s[1];
    pos->tran.z = q[2] / unit - s[2];
    pos->a = q[3] * 180.0 / PM_PI;
    pos->b = q[4] * 180.0 / PM_PI;
    pos->c = q[5] * 180.0 / PM_PI;
    *hd->last_iter = iterations;
    if (iterations > *hd->max_iter) {
        *hd->max_iter = iterations;
    }
    *hd->fwd_kins_fail = 0;
    return 0;
}

/* switchkins types 1 and 2 (genhexkins' identity and its default userk): joints 0..5 are
 * X Y Z A B C. */
static void identity_forward(const double *joints, EmcPose *pos)
{
    pos->tran.x = joints[0];
    pos->tran.y = joints[1];
    pos->tran.z = joints[2];
    pos->a = joints[3];
    pos->b = joints[4];
    pos->c = joints[5];
}

static void identity_inverse(const EmcPose *pos, double *joints)
{
    joints[0] = pos->tran.x;
    joints[1] = pos->tran.y;
    joints[2] = pos->tran.z;
    joints[3] = pos->a;
    joints[4] = pos->b;
    joints[5] = pos->c;
}

static void write_gui(const EmcPose *p)
{
    const double v[6] = {p->tran.x, p->tran.y, p->tran.z, p->a, p->b, p->c};
    int k;
    for (k = 0; k < 6; k++) {
        *hd->gui[k] = v[k];
        *hd->skgui[k] = v[k];
    }
}

int kinematicsForward(const double *joints, EmcPose *pos, const KINEMATICS_FORWARD_FLAGS *fflags,
                      KINEMATICS_INVERSE_FLAGS *iflags)
{
    int r;
    (void)fflags;
    (void)iflags;
    if (switchkins_type != 0) {
        /* The joints are still the struts: as genhexkins, the hexapod's FK follows them from
         * its last answer, for the GUI pins and for the switch back to type 0. */
        identity_forward(joints, pos);
        if (hexaKinematicsForward(joints, &lastpose) == 0) {
            write_gui(&lastpose);
        }
        return 0;
    }
    /* Back from another type, the pose passed in is in that type's coordinates: start from
     * the last hexapod answer instead, as switchkins does. */
    if (use_lastpose) {
        *pos = lastpose;
        use_lastpose = 0;
    }
    r = hexaKinematicsForward(joints, pos);
    lastpose = *pos;
    if (r == 0) {
        write_gui(pos);
    }
    return r;
}

int kinematicsInverse(const EmcPose *pos, double *joints, const KINEMATICS_INVERSE_FLAGS *iflags,
                      KINEMATICS_FORWARD_FLAGS *fflags)
{
    (void)iflags;
    (void)fflags;
    if (switchkins_type != 0) {
        identity_inverse(pos, joints);
        return 0;
    }
    return hexaKinematicsInverse(pos, joints);
}

KINEMATICS_TYPE kinematicsType(void)
{
    return KINEMATICS_BOTH;
}

int kinematicsSwitchable(void)
{
    return 1;
}

int kinematicsSwitch(int new_type)
{
    int k;
    if (new_type < 0 || new_type > 2) {
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": kinematicsSwitch: no type %d (0, 1 or 2)\n",
                        new_type);
        for (k = 0; k < 3; k++) {
            *hd->kinstype_is[k] = 0;
        }
        return -1;
    }
    switchkins_type = new_type;
    for (k = 0; k < 3; k++) {
        *hd->kinstype_is[k] = (k == new_type);
    }
    use_lastpose = (new_type == 0);
    return 0;
}

EXPORT_SYMBOL(kinematicsSwitchable);
EXPORT_SYMBOL(kinematicsSwitch);
EXPORT_SYMBOL(kinematicsType);
EXPORT_SYMBOL(kinematicsForward);
EXPORT_SYMBOL(kinematicsInverse);

/* True when a machine file's text says orientation = "xyz" (TOML) or "orientation": "xyz"
 * (JSON): the angles of the core's poses are then genhexkins' A B C. */
static int orientation_is_xyz(const char *text)
{
    const char *p = text;
    while ((p = strstr(p, "orientation")) != NULL) {
        p += strlen("orientation");
        while (*p == '"' || *p == ' ' || *p == '\t') {
            p++;
        }
        if (*p != '=' && *p != ':') {
            continue;
        }
        p++;
        while (*p == ' ' || *p == '\t') {
            p++;
        }
        return (!strncmp(p, "\"xyz\"", 5) || !strncmp(p, "'xyz'", 5));
    }
    return 0;
}

/* Reads machine= at load time (user space: rtapi_app_main runs outside the servo thread). */
static int load_machine_file(void)
{
    FILE *f;
    char *text;
    long n;
    size_t got;
    HexaStatus st;

    if (!strcmp(units, "in") || !strcmp(units, "inch")) {
        unit = 0.0254;
    } else if (!strcmp(units, "mm")) {
        unit = 0.001;
    } else {
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": units=%s: give in or mm\n", units);
        return -1;
    }
    f = fopen(machine, "rb");
    if (!f) {
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": machine=%s: cannot open it\n", machine);
        return -1;
    }
    if (fseek(f, 0, SEEK_END) || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET)) {
        fclose(f);
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": machine=%s: cannot read it\n", machine);
        return -1;
    }
    text = malloc((size_t)n + 1);
    if (!text) {
        fclose(f);
        return -1;
    }
    got = fread(text, 1, (size_t)n, f);
    fclose(f);
    text[got] = '\0';
    if (!orientation_is_xyz(text)) {
        rtapi_print_msg(RTAPI_MSG_ERR,
                        PREFIX ": machine=%s: orientation must be \"xyz\" (genhexkins' A B C)\n",
                        machine);
        free(text);
        return -1;
    }
    st = hexa_machine_from_str(text, got, &mach);
    free(text);
    if (st != HEXA_OK) {
        report(machine);
        return -1;
    }
    rtapi_print_msg(RTAPI_MSG_INFO,
                    PREFIX ": machine=%s (units=%s): the base.N and platform.N pins are not used\n",
                    machine, units);
    return 0;
}

int rtapi_app_main(void)
{
    static const char axis[3] = {'x', 'y', 'z'};
    int i, k, res = 0;

    comp_id = hal_init(PREFIX);
    if (comp_id < 0) {
        return comp_id;
    }
    hd = hal_malloc(sizeof(*hd));
    if (!hd) {
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": hal_malloc failed\n");
        hal_exit(comp_id);
        return -1;
    }
    for (i = 0; i < NUM_STRUTS && !res; i++) {
        for (k = 0; k < 3 && !res; k++) {
            res += hal_pin_float_newf(HAL_IN, &hd->base[i][k], comp_id, PREFIX ".base.%d.%c", i,
                                      axis[k]);
            res += hal_pin_float_newf(HAL_IN, &hd->platform[i][k], comp_id,
                                      PREFIX ".platform.%d.%c", i, axis[k]);
            if (!res) {
                *hd->base[i][k] = default_base[i][k];
                *hd->platform[i][k] = default_platform[i][k];
            }
        }
    }
    res += hal_pin_u32_newf(HAL_OUT, &hd->last_iter, comp_id, PREFIX ".last-iterations");
    res += hal_pin_u32_newf(HAL_OUT, &hd->max_iter, comp_id, PREFIX ".max-iterations");
    res += hal_pin_float_newf(HAL_IN, &hd->max_error, comp_id, PREFIX ".max-error");
    res += hal_pin_float_newf(HAL_IN, &hd->conv_criterion, comp_id,
                              PREFIX ".convergence-criterion");
    res += hal_pin_u32_newf(HAL_IN, &hd->iter_limit, comp_id, PREFIX ".limit-iterations");
    res += hal_pin_float_newf(HAL_IN, &hd->tool_offset, comp_id, PREFIX ".tool-offset");
    res += hal_pin_float_newf(HAL_IN, &hd->spindle_offset, comp_id, PREFIX ".spindle-offset");
    res += hal_pin_bit_newf(HAL_OUT, &hd->fwd_kins_fail, comp_id, PREFIX ".fwd-kins-fail");
    /* switchkins' pins (genhexkins creates them under these very names). */
    res += hal_pin_bit_newf(HAL_OUT, &hd->kinstype_is[0], comp_id, "kinstype.is-0");
    res += hal_pin_bit_newf(HAL_OUT, &hd->kinstype_is[1], comp_id, "kinstype.is-1");
    res += hal_pin_bit_newf(HAL_OUT, &hd->kinstype_is[2], comp_id, "kinstype.is-2");
    for (k = 0; k < 6; k++) {
        static const char gui_axis[6] = {'x', 'y', 'z', 'a', 'b', 'c'};
        res += hal_pin_float_newf(HAL_IN, &hd->gui[k], comp_id, PREFIX ".%c", gui_axis[k]);
        res += hal_pin_float_newf(HAL_IN, &hd->skgui[k], comp_id, "skgui.%c", gui_axis[k]);
    }
    if (res) {
        rtapi_print_msg(RTAPI_MSG_ERR, PREFIX ": cannot create its HAL pins\n");
        hal_exit(comp_id);
        return -1;
    }
    *hd->last_iter = 0;
    *hd->max_iter = 0;
    *hd->max_error = 500.0;
    *hd->conv_criterion = 1e-9;
    *hd->iter_limit = 120;
    *hd->tool_offset = 0.0;
    *hd->spindle_offset = 0.0;
    *hd->fwd_kins_fail = 0;
    kinematicsSwitch(0);
    use_lastpose = 0;

    if (machine && machine[0]) {
        res = load_machine_file();
    } else {
        res = sync_geometry();
    }
    if (res) {
        hal_exit(comp_id);
        return -1;
    }
    hal_ready(comp_id);
    return 0;
}

void rtapi_app_exit(void)
{
    if (mach) {
        hexa_machine_free(mach);
        mach = NULL;
    }
    hal_exit(comp_id);
}
