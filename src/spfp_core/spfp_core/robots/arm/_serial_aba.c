/* The arm plant's forward dynamics and RK4 integrator in C: Featherstone's articulated-body algorithm
 * (ABA) for a serial chain of 1-DoF revolute joints, on parameters read from a Pinocchio model
 * (spfp_core/robots/arm/serial_chain.py). It evaluates what pin.aba evaluates for such a chain, in the same order of
 * passes, with joint armature; tests/test_serial_aba.py checks it against pin.aba and the Pinocchio RK4 of
 * plants.py. Built beside the mypyc modules when SPFP_COMPILE=1 (setup.py); plants.py falls back to
 * Pinocchio when it is not there.
 *
 * Why: through its Python bindings one pin.aba call costs ~1.4 us, of which the algorithm itself is a
 * small part for 4 joints; the plant's RK4 (4 stages x 2 substeps per control period) was about half of an
 * embedded control step (docs/performance.md).
 *
 * Conventions (Pinocchio's): spatial motion (linear, angular) and force (linear, moment), both at the
 * frame's origin in the frame's coordinates; a joint's placement (R, p) maps joint-frame coordinates to
 * the parent's at q = 0, x_parent = R x_joint + p; joint i rotates about axis a_i of its own frame. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define MAX_JOINTS 16
/* per joint: placement rotation R (9, row-major), translation p (3), axis a (3), mass m (1), centre of
 * mass c (3), rotational inertia about the centre of mass (9, row-major), armature (1) */
#define PARAMS_PER_JOINT 29

typedef struct {
    double R[9], p[3], a[3], armature;
    double I6[36]; /* spatial inertia, row-major 6x6 */
} Joint;

typedef struct {
    PyObject_HEAD int n;
    double gravity[3];
    double damping[MAX_JOINTS];
    Joint j[MAX_JOINTS];
    int frame_joint;   /* the output point's joint (0-based; -1: none given) */
    double frame_p[3]; /* the point in that joint's frame */
} Chain;

static void cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* R^T x */
static void mul_t3(const double *R, const double *x, double *out)
{
    for (int i = 0; i < 3; i++) out[i] = R[i] * x[0] + R[3 + i] * x[1] + R[6 + i] * x[2];
}

/* R x */
static void mul3(const double *R, const double *x, double *out)
{
    for (int i = 0; i < 3; i++) out[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
}

/* Pinocchio's M.actInv(m): a parent-frame motion m in the child frame of M = (R, p) */
static void motion_inv(const double *R, const double *p, const double *m, double *out)
{
    double pw[3], d[3];
    cross3(p, m + 3, pw);
    for (int i = 0; i < 3; i++) d[i] = m[i] - pw[i];
    mul_t3(R, d, out);
    mul_t3(R, m + 3, out + 3);
}

/* Pinocchio's M.act(f): a child-frame force f in the parent frame */
static void force_act(const double *R, const double *p, const double *f, double *out)
{
    double rn[3], pf[3];
    mul3(R, f, out);
    mul3(R, f + 3, rn);
    cross3(p, out, pf);
    for (int i = 0; i < 3; i++) out[3 + i] = rn[i] + pf[i];
}

/* 3x3 products, row-major */
static void mm3(const double *A, const double *B, double *out)
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) out[3 * r + c] = A[3 * r] * B[c] + A[3 * r + 1] * B[3 + c] + A[3 * r + 2] * B[6 + c];
}

/* R S R^T */
static void rotate3(const double *R, const double *S, double *out)
{
    double t[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) t[3 * r + c] = S[3 * r] * R[3 * c] + S[3 * r + 1] * R[3 * c + 1] + S[3 * r + 2] * R[3 * c + 2];
    mm3(R, t, out);
}

/* parent += X^T Ia X, X = motion_inv's matrix [[R^T, -R^T P], [0, R^T]], P = [p]x. With Ia = [[A, B],
 * [B^T, C]] and A' = R A R^T (likewise B', C'): X^T Ia X = [[A', B' - A' P], [B'^T + P A', C' + P B' - B'^T P
 * - P A' P]] */
static void add_inertia_to_parent(const double *R, const double *p, const double *Ia, double *parent)
{
    double A[9], B[9], C[9], Ar[9], Br[9], Cr[9], AP[9], PA[9], PB[9], BtP[9], PAP[9];
    double P[9] = {0, -p[2], p[1], p[2], 0, -p[0], -p[1], p[0], 0};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            A[3 * r + c] = Ia[6 * r + c];
            B[3 * r + c] = Ia[6 * r + 3 + c];
            C[3 * r + c] = Ia[6 * (3 + r) + 3 + c];
        }
    rotate3(R, A, Ar);
    rotate3(R, B, Br);
    rotate3(R, C, Cr);
    mm3(Ar, P, AP);
    mm3(P, Ar, PA);
    mm3(P, Br, PB);
    double Bt[9] = {Br[0], Br[3], Br[6], Br[1], Br[4], Br[7], Br[2], Br[5], Br[8]};
    mm3(Bt, P, BtP);
    mm3(PA, P, PAP);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            int k = 3 * r + c;
            parent[6 * r + c] += Ar[k];
            parent[6 * r + 3 + c] += Br[k] - AP[k];
            parent[6 * (3 + r) + c] += Bt[k] + PA[k];
            parent[6 * (3 + r) + 3 + c] += Cr[k] + PB[k] - BtP[k] - PAP[k];
        }
}

/* the joint's placement composed with its rotation by q about its axis (Rodrigues) */
static void joint_transform(const Joint *jt, double q, double *R)
{
    const double *a = jt->a;
    double cq = cos(q), sq = sin(q), vq = 1.0 - cq;
    double rot[9] = {
        cq + vq * a[0] * a[0],        vq * a[0] * a[1] - sq * a[2], vq * a[0] * a[2] + sq * a[1],
        vq * a[1] * a[0] + sq * a[2], cq + vq * a[1] * a[1],        vq * a[1] * a[2] - sq * a[0],
        vq * a[2] * a[0] - sq * a[1], vq * a[2] * a[1] + sq * a[0], cq + vq * a[2] * a[2],
    };
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            R[3 * r + c] = jt->R[3 * r] * rot[c] + jt->R[3 * r + 1] * rot[3 + c] + jt->R[3 * r + 2] * rot[6 + c];
}

/* qdd = ABA(q, v, tau): Featherstone's three passes, as pinocchio::aba */
static void aba(const Chain *ch, const double *q, const double *v, const double *tau, double *qdd)
{
    int n = ch->n;
    double R[MAX_JOINTS][9], vel[MAX_JOINTS][6], c[MAX_JOINTS][6], IA[MAX_JOINTS][36], pA[MAX_JOINTS][6];
    double U[MAX_JOINTS][6], D[MAX_JOINTS], u[MAX_JOINTS];
    static const double zero6[6] = {0, 0, 0, 0, 0, 0};

    for (int i = 0; i < n; i++) { /* pass 1: velocities, bias accelerations and forces */
        const Joint *jt = &ch->j[i];
        const double *a = jt->a;
        joint_transform(jt, q[i], R[i]);
        motion_inv(R[i], jt->p, i ? vel[i - 1] : zero6, vel[i]);
        for (int k = 0; k < 3; k++) vel[i][3 + k] += a[k] * v[i];
        double sq[3] = {a[0] * v[i], a[1] * v[i], a[2] * v[i]};
        cross3(vel[i], sq, c[i]); /* v x (S qd), S = (0, a) */
        cross3(vel[i] + 3, sq, c[i] + 3);
        memcpy(IA[i], jt->I6, sizeof(jt->I6));
        double h[6];
        for (int r = 0; r < 6; r++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++) s += jt->I6[6 * r + k] * vel[i][k];
            h[r] = s;
        }
        double wl[3], wa[3], vl[3]; /* v x* h = (w x h_lin, w x h_ang + v_lin x h_lin) */
        cross3(vel[i] + 3, h, wl);
        cross3(vel[i] + 3, h + 3, wa);
        cross3(vel[i], h, vl);
        for (int k = 0; k < 3; k++) {
            pA[i][k] = wl[k];
            pA[i][3 + k] = wa[k] + vl[k];
        }
    }
    for (int i = n - 1; i >= 0; i--) { /* pass 2: articulated inertias, from the tip */
        const double *a = ch->j[i].a;
        for (int r = 0; r < 6; r++) U[i][r] = IA[i][6 * r + 3] * a[0] + IA[i][6 * r + 4] * a[1] + IA[i][6 * r + 5] * a[2];
        D[i] = a[0] * U[i][3] + a[1] * U[i][4] + a[2] * U[i][5] + ch->j[i].armature;
        u[i] = tau[i] - (a[0] * pA[i][3] + a[1] * pA[i][4] + a[2] * pA[i][5]);
        if (i == 0) continue;
        double Ia[36], pa[6], f[6], UD[6];
        for (int r = 0; r < 6; r++) UD[r] = U[i][r] / D[i];
        for (int r = 0; r < 6; r++)
            for (int k = 0; k < 6; k++) Ia[6 * r + k] = IA[i][6 * r + k] - UD[r] * U[i][k];
        for (int r = 0; r < 6; r++) {
            double s = 0.0;
            for (int k = 0; k < 6; k++) s += Ia[6 * r + k] * c[i][k];
            pa[r] = pA[i][r] + s + UD[r] * u[i];
        }
        add_inertia_to_parent(R[i], ch->j[i].p, Ia, IA[i - 1]);
        force_act(R[i], ch->j[i].p, pa, f);
        for (int r = 0; r < 6; r++) pA[i - 1][r] += f[r];
    }
    double acc_prev[6] = {-ch->gravity[0], -ch->gravity[1], -ch->gravity[2], 0, 0, 0}, acc[6];
    for (int i = 0; i < n; i++) { /* pass 3: accelerations, from the base */
        const double *a = ch->j[i].a;
        motion_inv(R[i], ch->j[i].p, acc_prev, acc);
        for (int k = 0; k < 6; k++) acc[k] += c[i][k];
        double s = 0.0;
        for (int k = 0; k < 6; k++) s += U[i][k] * acc[k];
        qdd[i] = (u[i] - s) / D[i];
        for (int k = 0; k < 3; k++) acc[3 + k] += a[k] * qdd[i];
        memcpy(acc_prev, acc, sizeof(acc));
    }
}

/* tau = RNEA(q, v, a) = M(q) a + C(q, v) v + G(q), armature included (M's diagonal), no damping: as
 * pinocchio::rnea, a forward pass of velocities, accelerations and forces and a backward pass of torques */
static void rnea(const Chain *ch, const double *q, const double *v, const double *acc, double *tau)
{
    int n = ch->n;
    double R[MAX_JOINTS][9], f[MAX_JOINTS][6];
    double vel[6] = {0, 0, 0, 0, 0, 0}, a6[6] = {-ch->gravity[0], -ch->gravity[1], -ch->gravity[2], 0, 0, 0};
    for (int i = 0; i < n; i++) {
        const Joint *jt = &ch->j[i];
        const double *ax = jt->a;
        double vi[6], ai[6], sq[3] = {ax[0] * v[i], ax[1] * v[i], ax[2] * v[i]}, c[6], h[6], g[6];
        joint_transform(jt, q[i], R[i]);
        motion_inv(R[i], jt->p, vel, vi);
        motion_inv(R[i], jt->p, a6, ai);
        for (int k = 0; k < 3; k++) vi[3 + k] += sq[k];
        cross3(vi, sq, c); /* v x (S qd) */
        cross3(vi + 3, sq, c + 3);
        for (int k = 0; k < 6; k++) ai[k] += c[k];
        for (int k = 0; k < 3; k++) ai[3 + k] += ax[k] * acc[i];
        for (int r = 0; r < 6; r++) {
            double sh = 0.0, sg = 0.0;
            for (int k = 0; k < 6; k++) {
                sh += jt->I6[6 * r + k] * vi[k];
                sg += jt->I6[6 * r + k] * ai[k];
            }
            h[r] = sh;
            g[r] = sg;
        }
        double wl[3], wa[3], vl[3]; /* f = I a + v x* (I v) */
        cross3(vi + 3, h, wl);
        cross3(vi + 3, h + 3, wa);
        cross3(vi, h, vl);
        for (int k = 0; k < 3; k++) {
            f[i][k] = g[k] + wl[k];
            f[i][3 + k] = g[3 + k] + wa[k] + vl[k];
        }
        memcpy(vel, vi, sizeof(vi));
        memcpy(a6, ai, sizeof(ai));
    }
    for (int i = n - 1; i >= 0; i--) {
        const double *ax = ch->j[i].a;
        tau[i] = ax[0] * f[i][3] + ax[1] * f[i][4] + ax[2] * f[i][5] + ch->j[i].armature * acc[i];
        if (i == 0) continue;
        double fp[6];
        force_act(R[i], ch->j[i].p, f[i], fp);
        for (int k = 0; k < 6; k++) f[i - 1][k] += fp[k];
    }
}

/* The output frame's origin y, its linear Jacobian J (3 x n, row-major; zero beyond its parent joint) and
 * dJ/dt v, all in world coordinates: what pin.forwardKinematics with a = 0, computeFrameJacobian and
 * getFrameClassicalAcceleration give in LOCAL_WORLD_ALIGNED. With the world axes z_j and origins p_j of
 * the joints up to the frame's parent J: J_j = z_j x (y - p_j), and with the angular velocities w_j and the
 * origins' velocities pd_j, dJ/dt v = sum_j v_j ((w_j x z_j) x (y - p_j) + z_j x (yd - pd_j)). */
static void wrist(const Chain *ch, const double *q, const double *v, double *y, double *J, double *acc)
{
    int n = ch->n, last = ch->frame_joint;
    double oR[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, op[3] = {0, 0, 0}, w[3] = {0, 0, 0}, vo[3] = {0, 0, 0};
    double z[MAX_JOINTS][3], p[MAX_JOINTS][3], pd[MAX_JOINTS][3], zd[MAX_JOINTS][3];
    for (int i = 0; i <= last; i++) {
        const Joint *jt = &ch->j[i];
        double Ri[9], t[3], wr[3], nR[9];
        mul3(oR, jt->p, t);
        for (int k = 0; k < 3; k++) p[i][k] = op[k] + t[k];
        cross3(w, t, wr); /* the joint's origin is fixed on the parent link */
        for (int k = 0; k < 3; k++) pd[i][k] = vo[k] + wr[k];
        joint_transform(jt, q[i], Ri);
        mm3(oR, Ri, nR);
        memcpy(oR, nR, sizeof(nR));
        mul3(oR, jt->a, z[i]);
        for (int k = 0; k < 3; k++) w[k] += z[i][k] * v[i];
        cross3(w, z[i], zd[i]);
        memcpy(op, p[i], sizeof(op));
        memcpy(vo, pd[i], sizeof(vo));
    }
    double t[3], yd[3], wr[3];
    mul3(oR, ch->frame_p, t);
    for (int k = 0; k < 3; k++) y[k] = op[k] + t[k];
    cross3(w, t, wr);
    for (int k = 0; k < 3; k++) {
        yd[k] = vo[k] + wr[k];
        acc[k] = 0.0;
    }
    for (int j = 0; j < n; j++) {
        double r[3], col[3] = {0, 0, 0};
        if (j <= last) {
            double dr[3], a1[3], a2[3];
            for (int k = 0; k < 3; k++) {
                r[k] = y[k] - p[j][k];
                dr[k] = yd[k] - pd[j][k];
            }
            cross3(z[j], r, col);
            cross3(zd[j], r, a1);
            cross3(z[j], dr, a2);
            for (int k = 0; k < 3; k++) acc[k] += v[j] * (a1[k] + a2[k]);
        }
        for (int k = 0; k < 3; k++) J[n * k + j] = col[k];
    }
}

/* the next RK4 stage's point from the last one's (velocity v_last, acceleration a_last), a step hs ahead:
 * velocity v = w + hs a_last, position qs = q + hs v_last, torque ts = tau - D v */
static void next_stage(int n, const double *q, const double *w, const double *tau, const double *d, double hs,
                       const double *v_last, const double *a_last, double *v, double *qs, double *ts)
{
    for (int i = 0; i < n; i++) {
        v[i] = w[i] + hs * a_last[i];
        qs[i] = q[i] + hs * v_last[i];
        ts[i] = tau[i] - d[i] * v[i];
    }
}

/* the plant's RK4 (plants.py's ArmPlant.step): a(q, v) = ABA(q, v, tau - D v), `substeps` steps over dt */
static void rk4(const Chain *ch, double *q, double *w, const double *tau, double dt, long substeps)
{
    int n = ch->n;
    const double *d = ch->damping;
    double h = dt / (double)substeps, hh = 0.5 * h, h6 = h / 6.0;
    double a[MAX_JOINTS], b[MAX_JOINTS], c[MAX_JOINTS], f[MAX_JOINTS];
    double vb[MAX_JOINTS], vc[MAX_JOINTS], ve[MAX_JOINTS], qs[MAX_JOINTS], ts[MAX_JOINTS];
    for (long s = 0; s < substeps; s++) {
        for (int i = 0; i < n; i++) ts[i] = tau[i] - d[i] * w[i];
        aba(ch, q, w, ts, a);
        next_stage(n, q, w, tau, d, hh, w, a, vb, qs, ts);
        aba(ch, qs, vb, ts, b);
        next_stage(n, q, w, tau, d, hh, vb, b, vc, qs, ts);
        aba(ch, qs, vc, ts, c);
        next_stage(n, q, w, tau, d, h, vc, c, ve, qs, ts);
        aba(ch, qs, ve, ts, f);
        for (int i = 0; i < n; i++) {
            q[i] += h6 * (w[i] + 2.0 * (vb[i] + vc[i]) + ve[i]);
            w[i] += h6 * (a[i] + 2.0 * (b[i] + c[i]) + f[i]);
        }
    }
}

/* a sequence of exactly n floats into out; on failure a Python error naming `what`. The sequence is copied
 * to a tuple first, so that a __float__ of an item cannot change it under us. */
static int read_vector(PyObject *obj, int n, const char *what, double *out)
{
    PyObject *seq = PySequence_Tuple(obj);
    if (!seq) return -1;
    if (PyTuple_GET_SIZE(seq) != n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d values, got %zd", what, n, PyTuple_GET_SIZE(seq));
        Py_DECREF(seq);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(seq, i));
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

static PyObject *to_tuple(const double *x, int n)
{
    PyObject *t = PyTuple_New(n);
    if (!t) return NULL;
    for (int i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble(x[i]);
        if (!f) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, i, f);
    }
    return t;
}

static int Chain_init(Chain *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"params", "gravity", "damping", "point_joint", "point", NULL};
    PyObject *params, *gravity, *damping, *point = NULL;
    int point_joint = -1;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOO|iO", kwlist, &params, &gravity, &damping, &point_joint, &point))
        return -1;
    Py_ssize_t len = PySequence_Size(params);
    if (len < 0) return -1;
    if (len == 0 || len % PARAMS_PER_JOINT || len / PARAMS_PER_JOINT > MAX_JOINTS) {
        PyErr_Format(PyExc_ValueError, "params: %zd values is not %d per joint for 1 to %d joints", len,
                     PARAMS_PER_JOINT, MAX_JOINTS);
        return -1;
    }
    int n = (int)(len / PARAMS_PER_JOINT);
    if (point_joint < -1 || point_joint >= n || (point_joint >= 0) != (point != NULL)) {
        PyErr_Format(PyExc_ValueError, "point_joint: %d is not a joint of %d, or given without its point", point_joint, n);
        return -1;
    }
    double flat[PARAMS_PER_JOINT * MAX_JOINTS], g[3], d[MAX_JOINTS], pt[3] = {0, 0, 0};
    if (read_vector(params, (int)len, "params", flat) || read_vector(gravity, 3, "gravity", g) ||
        read_vector(damping, n, "damping", d) || (point && read_vector(point, 3, "point", pt)))
        return -1; /* nothing of self changed */
    self->frame_joint = point_joint;
    memcpy(self->frame_p, pt, sizeof(pt));
    memcpy(self->gravity, g, sizeof(g));
    memcpy(self->damping, d, n * sizeof(double));
    self->n = n;
    for (int i = 0; i < n; i++) {
        const double *x = flat + PARAMS_PER_JOINT * i;
        Joint *jt = &self->j[i];
        memcpy(jt->R, x, 9 * sizeof(double));
        memcpy(jt->p, x + 9, 3 * sizeof(double));
        memcpy(jt->a, x + 12, 3 * sizeof(double));
        double m = x[15];
        const double *cm = x + 16, *Ic = x + 19;
        jt->armature = x[28];
        /* [[m 1, -m [c]x], [m [c]x, Ic - m [c]x [c]x]] */
        double cx[9] = {0, -cm[2], cm[1], cm[2], 0, -cm[0], -cm[1], cm[0], 0};
        memset(jt->I6, 0, sizeof(jt->I6));
        for (int r = 0; r < 3; r++) {
            jt->I6[6 * r + r] = m;
            for (int k = 0; k < 3; k++) {
                jt->I6[6 * r + 3 + k] = -m * cx[3 * r + k];
                jt->I6[6 * (3 + r) + k] = m * cx[3 * r + k];
                double cc = 0.0;
                for (int l = 0; l < 3; l++) cc += cx[3 * r + l] * cx[3 * l + k];
                jt->I6[6 * (3 + r) + 3 + k] = Ic[3 * r + k] - m * cc;
            }
        }
    }
    return 0;
}

static int initialised(const Chain *self)
{
    if (self->n > 0) return 1;
    PyErr_SetString(PyExc_RuntimeError, "SerialChain: not initialised (call SerialChain(params, gravity, damping))");
    return 0;
}

static PyObject *Chain_aba(Chain *self, PyObject *args)
{
    PyObject *oq, *ov, *ot;
    double q[MAX_JOINTS], v[MAX_JOINTS], tau[MAX_JOINTS], qdd[MAX_JOINTS];
    if (!initialised(self) || !PyArg_ParseTuple(args, "OOO", &oq, &ov, &ot)) return NULL;
    if (read_vector(oq, self->n, "q", q) || read_vector(ov, self->n, "v", v) || read_vector(ot, self->n, "tau", tau))
        return NULL;
    aba(self, q, v, tau, qdd);
    return to_tuple(qdd, self->n);
}

static PyObject *Chain_rk4(Chain *self, PyObject *args)
{
    PyObject *oq, *ov, *ot;
    double dt;
    long substeps;
    double x[2 * MAX_JOINTS], tau[MAX_JOINTS];
    if (!initialised(self) || !PyArg_ParseTuple(args, "OOOdl", &oq, &ov, &ot, &dt, &substeps)) return NULL;
    if (substeps < 1) {
        PyErr_Format(PyExc_ValueError, "substeps: %ld is not a positive count", substeps);
        return NULL;
    }
    int n = self->n;
    if (read_vector(oq, n, "q", x) || read_vector(ov, n, "v", x + n) || read_vector(ot, n, "tau", tau)) return NULL;
    rk4(self, x, x + n, tau, dt, substeps);
    return to_tuple(x, 2 * n);
}

static PyObject *Chain_rnea(Chain *self, PyObject *args)
{
    PyObject *oq, *ov, *oa;
    double q[MAX_JOINTS], v[MAX_JOINTS], a[MAX_JOINTS], tau[MAX_JOINTS];
    if (!initialised(self) || !PyArg_ParseTuple(args, "OOO", &oq, &ov, &oa)) return NULL;
    if (read_vector(oq, self->n, "q", q) || read_vector(ov, self->n, "v", v) || read_vector(oa, self->n, "a", a))
        return NULL;
    rnea(self, q, v, a, tau);
    for (int i = 0; i < self->n; i++) tau[i] += self->damping[i] * v[i];
    return to_tuple(tau, self->n);
}

static PyObject *Chain_point(Chain *self, PyObject *args)
{
    PyObject *oq, *ov;
    double q[MAX_JOINTS], v[MAX_JOINTS], y[3], J[3 * MAX_JOINTS], acc[3];
    if (!initialised(self) || !PyArg_ParseTuple(args, "OO", &oq, &ov)) return NULL;
    if (self->frame_joint < 0) {
        PyErr_SetString(PyExc_RuntimeError, "SerialChain: no output point (pass point_joint and point)");
        return NULL;
    }
    if (read_vector(oq, self->n, "q", q) || read_vector(ov, self->n, "v", v)) return NULL;
    wrist(self, q, v, y, J, acc);
    PyObject *ty = to_tuple(y, 3), *tj = to_tuple(J, 3 * self->n), *ta = to_tuple(acc, 3);
    if (!ty || !tj || !ta) {
        Py_XDECREF(ty);
        Py_XDECREF(tj);
        Py_XDECREF(ta);
        return NULL;
    }
    return Py_BuildValue("(NNN)", ty, tj, ta);
}

static PyMethodDef Chain_methods[] = {
    {"aba", (PyCFunction)Chain_aba, METH_VARARGS,
     "aba(q, v, tau) -> qdd: the joint accelerations [rad/s^2] under joint torques tau [N m] (no damping)."},
    {"rk4", (PyCFunction)Chain_rk4, METH_VARARGS,
     "rk4(q, v, tau, dt, substeps) -> q+ and v+ as one tuple: `substeps` RK4 steps over dt [s] of\n"
     "qdd = aba(q, v, tau - damping v), tau held constant."},
    {"rnea", (PyCFunction)Chain_rnea, METH_VARARGS,
     "rnea(q, v, a) -> tau: M(q) a + C(q, v) v + G(q) + damping v [N m], as pin.rnea plus the damping."},
    {"point", (PyCFunction)Chain_point, METH_VARARGS,
     "point(q, v) -> (y, J, dJ/dt v): the output point [m] in the base frame, its linear Jacobian (3 x n,\n"
     "row-major) and its acceleration at zero joint accelerations [m/s^2]."},
    {NULL, NULL, 0, NULL},
};

static PyObject *Chain_joints(Chain *self, void *closure)
{
    (void)closure;
    return PyLong_FromLong(self->n);
}

static PyGetSetDef Chain_getset[] = {
    {"joints", (getter)Chain_joints, NULL, "number of joints", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject ChainType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "spfp_core.robots.arm._serial_aba.SerialChain",
    .tp_doc = "SerialChain(params, gravity, damping): a serial chain of revolute joints (serial_chain.py)",
    .tp_basicsize = sizeof(Chain),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Chain_init,
    .tp_methods = Chain_methods,
    .tp_getset = Chain_getset,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_serial_aba",
    "The arm plant's ABA and RK4 in C for serial revolute chains (see the source's header).", -1, NULL,
};

PyMODINIT_FUNC PyInit__serial_aba(void)
{
    if (PyType_Ready(&ChainType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&ChainType);
    if (PyModule_AddObject(m, "SerialChain", (PyObject *)&ChainType) < 0) {
        Py_DECREF(&ChainType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "PARAMS_PER_JOINT", PARAMS_PER_JOINT) < 0 ||
        PyModule_AddIntConstant(m, "MAX_JOINTS", MAX_JOINTS) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
