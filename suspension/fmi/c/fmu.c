/* FMI 2.0 Model Exchange and Co-Simulation wrapper of the suspension platform.

   Part of the Python package "suspension" (MIT license), which writes model_data.h (the
   sizes, names and defaults of one FMU) and model_functions.c (CasADi's generated code of
   the model: susp_rhs, susp_out, susp_kf, susp_strut and, for the nonlinear model,
   susp_ind and susp_res) beside this file; see suspension/fmi/export.py. Compile this file alone:
       cc -std=c99 -O2 -shared -fPIC -fvisibility=hidden -o <id>.so fmu.c -lm

   The static equilibrium is computed at initialisation (LU solve of K U = F, then for the
   nonlinear model Newton's method). The nonlinear element laws are frozen in modes
   between state events (one mode per event indicator: the indicator's sign at the last
   event). Co-Simulation integrates with the Dormand-Prince 5(4) pair, adaptive, locating
   state events on its continuous extension. */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_data.h"
#include "model_functions.c"

#define NM (NZ > 0 ? NZ : 1)

typedef enum { M_INSTANTIATED = 1, M_INIT = 2, M_EVENT = 4, M_CONT = 8, M_STEP = 16,
               M_TERMINATED = 32, M_ERROR = 64 } Mode;

typedef struct {
    double p[NP], w[NW];          /* parameters and settings (booleans as 0/1) */
    double u[NU], du[NU];         /* inputs at t_u, and their rates (Co-Simulation) */
    double t_u;                   /* time the inputs were given at */
    double x[NX], xs[NQ], s[4];   /* state, static state, static strut compressions */
    double m[NM];                 /* modes of the element laws */
    double xdot[NX], y[NY];       /* derivatives and outputs at (time, x, inputs) */
    double time, tol, h;          /* time; CS: relative tolerance, last step size */
    int fresh;                    /* xdot and y are up to date */
    int static_ok;                /* xs, s computed from the current parameters */
    int mode;
    long n_steps, n_events;
} Data;

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    fmi2Type type;
    int log_events;
    Data d;
} Instance;

/* -- logging --------------------------------------------------------------------------- */

static void logf_(Instance* c, fmi2Status st, const char* cat, const char* fmt, ...) {
    char buf[1024];
    va_list ap;
    if (!c->cb.logger) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, "%s", buf);
}

static fmi2Status fail(Instance* c, const char* fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    logf_(c, fmi2Error, "logStatusError", "%s", buf);
    return fmi2Error;
}

static int allowed(Instance* c, const char* f, int modes) {
    if (!c) return 0;
    if (!(c->d.mode & modes)) {
        fail(c, "%s may not be called in this state of the FMU", f);
        return 0;
    }
    return 1;
}

/* -- the generated functions ----------------------------------------------------------- */

typedef int (*cfun)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);

static int call(cfun f, const double** arg, double** res) {
    casadi_int iw[SZ_IW + 1];
    casadi_real w[SZ_W + 1];
    return f(arg, res, iw, w, 0);
}

/* The inputs at time t: linear from t_u with the rates du (zero unless set, and always in
   Model Exchange, whose importer sets the inputs at every time it evaluates). */
static void inputs_at(const Data* d, double t, double* u) {
    int i;
    for (i = 0; i < NU; i++) u[i] = d->u[i] + d->du[i] * (t - d->t_u);
}

static void rhs(const Data* d, double t, const double* x, double* xdot) {
    double u[NU];
    const double* arg[6];
    double* res[1];
    inputs_at(d, t, u);
    arg[0] = x; arg[1] = u; arg[2] = d->p; arg[3] = d->w; arg[4] = d->m; arg[5] = d->s;
    res[0] = xdot;
    call(susp_rhs, arg, res);
}

static void indicators(const Data* d, double t, const double* x, double* z) {
#if NZ > 0
    double u[NU];
    const double* arg[5];
    double* res[1];
    inputs_at(d, t, u);
    arg[0] = x; arg[1] = u; arg[2] = d->p; arg[3] = d->w; arg[4] = d->s;
    res[0] = z;
    call(susp_ind, arg, res);
#else
    (void)d; (void)t; (void)x; (void)z;
#endif
}

static void update(Data* d) {
    double u[NU];
    const double* arg[6];
    double* res[1];
    if (d->fresh) return;
    rhs(d, d->time, d->x, d->xdot);
    inputs_at(d, d->time, u);
    arg[0] = d->x; arg[1] = u; arg[2] = d->p; arg[3] = d->w; arg[4] = d->m; arg[5] = d->s;
    res[0] = d->y;
    call(susp_out, arg, res);
    d->fresh = 1;
}

/* Every mode from its indicator's sign at the current state; the number changed. */
static int set_modes(Instance* c) {
    int changed = 0;
#if NZ > 0
    Data* d = &c->d;
    double z[NZ];
    int i;
    indicators(d, d->time, d->x, z);
    for (i = 0; i < NZ; i++) {
        double m = z[i] > 0 ? 1.0 : 0.0;
        if (m != d->m[i]) {
            changed++;
            if (c->log_events)
                logf_(c, fmi2OK, "logEvents", "t = %.12g s: %s %s (indicator %.3g)", d->time,
                      Z_NAME[i], m > 0 ? "on" : "off", z[i]);
        }
        d->m[i] = m;
    }
    d->fresh = 0;
#endif
    (void)c;
    return changed;
}

/* -- the static equilibrium ------------------------------------------------------------ */

/* Solve A x = b for the column-major n x n matrix A (overwritten) by LU with partial
   pivoting; b becomes x. Returns 0, or -1 for a (numerically) singular A. */
static int lu_solve(int n, double* A, double* b) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int piv = k;
        double big = fabs(A[k + k * n]), t;
        for (i = k + 1; i < n; i++)
            if (fabs(A[i + k * n]) > big) { big = fabs(A[i + k * n]); piv = i; }
        if (!(big > 0) || !isfinite(big)) return -1;
        if (piv != k) {
            for (j = 0; j < n; j++) {
                t = A[k + j * n];
                A[k + j * n] = A[piv + j * n];
                A[piv + j * n] = t;
            }
            t = b[k]; b[k] = b[piv]; b[piv] = t;
        }
        for (i = k + 1; i < n; i++) {
            double f = A[i + k * n] / A[k + k * n];
            A[i + k * n] = 0.0;
            for (j = k + 1; j < n; j++) A[i + j * n] -= f * A[k + j * n];
            b[i] -= f * b[k];
        }
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= A[i + j * n] * b[j];
        b[i] = s / A[i + i * n];
    }
    return 0;
}

static fmi2Status check_parameters(Instance* c) {
    const Data* d = &c->d;
    int i;
    for (i = 0; i < NP; i++) {
        double v = d->p[i], lo = P_LOWER[i];
        if (!isfinite(v))
            return fail(c, "parameter %s is %g; it must be finite", P_NAME[i], v);
        if (v < lo || (v == lo && !P_LOWER_INCLUSIVE[i]))
            return fail(c, "parameter %s is %g %s; it must be %s %g", P_NAME[i], v, P_UNIT[i],
                        P_LOWER_INCLUSIVE[i] ? ">=" : ">", lo);
    }
    for (i = 0; i < NW; i++)
        if (!isfinite(d->w[i]))
            return fail(c, "parameter %s is %g; it must be finite", W_NAME[i], d->w[i]);
#if NONLINEAR
    {
        static const int nonneg[4] = {W_STOP_STIFFNESS_N_PER_M, W_STOP_CUBIC_N_PER_M3,
                                      W_COMPRESSION_DAMPING, W_REBOUND_DAMPING};
        int on = d->w[W_BUMP_STOP] > 0.5 || d->w[W_REBOUND_STOP] > 0.5;
        for (i = 0; i < 4; i++)
            if (d->w[nonneg[i]] < 0)
                return fail(c, "parameter %s is %g; it must be >= 0", W_NAME[nonneg[i]],
                            d->w[nonneg[i]]);
        if (d->w[W_BUMP_STOP] > 0.5 && !(d->w[W_BUMP_CLEARANCE_M] > 0))
            return fail(c, "parameter bump_clearance_m is %g m; it must be > 0 with bump_stop",
                        d->w[W_BUMP_CLEARANCE_M]);
        if (d->w[W_REBOUND_STOP] > 0.5 && !(d->w[W_REBOUND_CLEARANCE_M] > 0))
            return fail(c, "parameter rebound_clearance_m is %g m; it must be > 0 with "
                        "rebound_stop", d->w[W_REBOUND_CLEARANCE_M]);
        if (on && d->w[W_STOP_STIFFNESS_N_PER_M] == 0 && d->w[W_STOP_CUBIC_N_PER_M3] == 0)
            return fail(c, "a bump or rebound stop needs stop_stiffness_N_per_m or "
                        "stop_cubic_N_per_m3 > 0 (the stops' rates)");
        if (d->w[W_I_ZZ_FLAT_PLATE] < 0.5 && !(d->w[W_I_ZZ_KG_M2] > 0))
            return fail(c, "parameter I_zz_kg_m2 is %g kg m^2; it must be > 0 (or set "
                        "I_zz_flat_plate)", d->w[W_I_ZZ_KG_M2]);
    }
#endif
    return fmi2OK;
}

/* The static state of the current parameters, then the state at rest there. */
static fmi2Status ensure_static(Instance* c) {
    Data* d = &c->d;
    double K[NQ * NQ], q[NQ];
    const double* arg[3];
    double* res[2];
    int i;
    if (d->static_ok) return fmi2OK;
    if (check_parameters(c) != fmi2OK) return fmi2Error;
    arg[0] = d->p; res[0] = K; res[1] = q;
    call(susp_kf, arg, res);
    if (lu_solve(NQ, K, q) != 0)
        return fail(c, "the stiffness matrix K is singular: the platform has no static "
                    "equilibrium; look at the springs and the geometry");
#if NONLINEAR
    {
        double r[NQ], J[NQ * NQ], scale[NQ];
        int it, done = 0;
        for (i = 0; i < NQ; i++) scale[i] = fabs(q[i]) > 1e-3 ? fabs(q[i]) : 1e-3;
        for (it = 0; it < 50 && !done; it++) {
            arg[0] = q; arg[1] = d->p; arg[2] = d->w; res[0] = r; res[1] = J;
            call(susp_res, arg, res);
            for (i = 0; i < NQ; i++) r[i] = -r[i];
            if (lu_solve(NQ, J, r) != 0)
                return fail(c, "the nonlinear static equilibrium cannot be found: its "
                            "Jacobian is singular");
            done = 1;
            for (i = 0; i < NQ; i++) {
                q[i] += r[i];
                if (!(fabs(r[i]) <= 1e-12 * scale[i] + 1e-15)) done = 0;
            }
        }
        if (!done)
            return fail(c, "the nonlinear static equilibrium did not converge in 50 Newton "
                        "steps");
    }
#endif
    for (i = 0; i < NQ; i++)
        if (!isfinite(q[i]))
            return fail(c, "the static equilibrium is not finite: the parameters' products "
                        "overflow");
    arg[0] = q; arg[1] = d->p; res[0] = d->s;
    call(susp_strut, arg, res);
    for (i = 0; i < NQ; i++) { d->xs[i] = q[i]; d->x[i] = q[i]; d->x[NQ + i] = 0.0; }
    d->static_ok = 1;
    d->fresh = 0;
    set_modes(c);
    return fmi2OK;
}

/* -- Co-Simulation: Dormand-Prince 5(4) with state events ------------------------------ */

static const double DP_C[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
static const double DP_A[6][5] = {
    {0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656}};
static const double DP_B[6] = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784,
                               11.0 / 84};
static const double DP_E[7] = {-71.0 / 57600, 0.0, 71.0 / 16695, -71.0 / 1920,
                               17253.0 / 339200, -22.0 / 525, 1.0 / 40};
/* The continuous extension of SciPy's RK45 (Shampine 1986): x(t + s h) = x + h sum_j
   s^(j+1) sum_i P[i][j] k_i. */
static const double DP_P[7][4] = {
    {1.0, -2.8535800653862835, 3.0717434641059005, -1.1270175653862835},
    {0.0, 0.0, 0.0, 0.0},
    {0.0, 4.023133379230305, -6.249321565289, 2.675424484351598},
    {0.0, -3.7324019615885042, 10.068970589843675, -5.685526961588504},
    {0.0, 2.5548038301849423, -6.399112377351017, 3.5219323679207912},
    {0.0, -1.3744241142186024, 3.272657752246729, -1.7672812570757455},
    {0.0, 1.3824689317781436, -3.764937863556287, 2.382468931778144}};

/* One attempt from (t, x) with k[0] = f(t, x): x_new, the stages k[1..6] and the error
   norm (RMS of the error over atol + rtol max(|x - xs|, |x_new - xs|)). */
static double dp_attempt(const Data* d, double t, const double* x, double h,
                         double k[7][NX], double* xn, double rtol, double atol) {
    double xt[NX], err = 0.0;
    int s, j, i;
    for (s = 1; s < 6; s++) {
        for (i = 0; i < NX; i++) {
            double a = 0.0;
            for (j = 0; j < s; j++) a += DP_A[s][j] * k[j][i];
            xt[i] = x[i] + h * a;
        }
        rhs(d, t + DP_C[s] * h, xt, k[s]);
    }
    for (i = 0; i < NX; i++) {
        double a = 0.0;
        for (j = 0; j < 6; j++) a += DP_B[j] * k[j][i];
        xn[i] = x[i] + h * a;
    }
    rhs(d, t + h, xn, k[6]);
    for (i = 0; i < NX; i++) {
        double e = 0.0, ref = i < NQ ? d->xs[i] : 0.0, sc;
        for (j = 0; j < 7; j++) e += DP_E[j] * k[j][i];
        e *= h;
        sc = fabs(x[i] - ref) > fabs(xn[i] - ref) ? fabs(x[i] - ref) : fabs(xn[i] - ref);
        sc = atol + rtol * sc;
        err += (e / sc) * (e / sc);
    }
    return sqrt(err / NX);
}

#if NZ > 0
static void dense(const double* x, double h, double k[7][NX], double sigma, double* out) {
    int i, j, r;
    for (i = 0; i < NX; i++) {
        double acc = 0.0, pw = sigma;
        for (r = 0; r < 4; r++) {
            double q = 0.0;
            for (j = 0; j < 7; j++) q += DP_P[j][r] * k[j][i];
            acc += pw * q;
            pw *= sigma;
        }
        out[i] = x[i] + h * acc;
    }
}

/* Whether an indicator at (t, x) disagrees with its mode (a crossing since the event
   that set the mode). */
static int crossed(const Data* d, double t, const double* x) {
    double z[NZ];
    int i;
    indicators(d, t, x, z);
    for (i = 0; i < NZ; i++)
        if ((z[i] > 0 ? 1.0 : 0.0) != d->m[i]) return 1;
    return 0;
}
#endif

static fmi2Status cs_integrate(Instance* c, double t_end) {
    Data* d = &c->d;
    double k[7][NX], xn[NX];
    double rtol = d->tol, atol = 1e-2 * d->tol;
    double t = d->time, h = d->h, h_keep = 0.0;
    double eps = 1e-13 * (fabs(t_end) > 1.0 ? fabs(t_end) : 1.0);
    int truncated = 0, flips = 0, i;
    long steps = 0;
    (void)flips; (void)i;
    rhs(d, t, d->x, k[0]);
    if (!(h > 0)) h = (t_end - t) < 1e-3 ? (t_end - t) : 1e-3;
    while (t < t_end - eps) {
        double err, fac;
        if (h > t_end - t) h = t_end - t;
        err = dp_attempt(d, t, d->x, h, k, xn, rtol, atol);
        if (!isfinite(err))
            return fail(c, "the integration diverged at t = %.6g s (a non-finite state); "
                        "look at the parameters and the inputs", t);
        if (err > 1.0) {
            fac = 0.9 * pow(err, -0.2);
            h *= fac < 0.2 ? 0.2 : fac;
            if (h < 1e-12 * (fabs(t) > 1.0 ? fabs(t) : 1.0))
                return fail(c, "the integration's step fell below %.3g s at t = %.6g s", h, t);
            continue;
        }
#if NZ > 0
        if (!truncated && crossed(d, t + h, xn)) {
            /* the earliest crossing on the continuous extension, by bisection */
            double lo = 0.0, hi = 1.0, xm[NX];
            int it;
            for (it = 0; it < 60; it++) {
                double mid = 0.5 * (lo + hi);
                dense(d->x, h, k, mid, xm);
                if (crossed(d, t + mid * h, xm)) hi = mid; else lo = mid;
            }
            if (hi * h <= eps) {  /* at the start: switch the modes there and go on */
                double z[NZ];
                if (++flips > 100)
                    return fail(c, "the element laws chatter at t = %.6g s (more than 100 "
                                "mode switches without a step)", t);
                dense(d->x, h, k, hi, xm);
                indicators(d, t + hi * h, xm, z);
                for (i = 0; i < NZ; i++) d->m[i] = z[i] > 0 ? 1.0 : 0.0;
                d->n_events++;
                rhs(d, t, d->x, k[0]);
                continue;
            }
            if (hi < 1.0 - 1e-9) {  /* redo the step up to the crossing */
                h_keep = h;
                h *= hi;
                truncated = 1;
                continue;
            }
        }
#endif
        /* accept */
        memcpy(d->x, xn, sizeof xn);
        t += h;
        d->time = t;
        steps++;
        flips = 0;
        if (steps > 10000000L)
            return fail(c, "the integration needed more than 1e7 steps in one communication "
                        "step (t = %.6g s): the problem is stiff", t);
        fac = 0.9 * pow(err > 1e-10 ? err : 1e-10, -0.2);
        fac = fac < 0.2 ? 0.2 : (fac > 5.0 ? 5.0 : fac);
#if NZ > 0
        {
            double z[NZ];
            int changed = 0;
            indicators(d, t, d->x, z);
            for (i = 0; i < NZ; i++) {
                double m = z[i] > 0 ? 1.0 : 0.0;
                if (m != d->m[i]) { d->m[i] = m; changed = 1; }
            }
            if (changed) {
                d->n_events++;
                if (c->log_events)
                    logf_(c, fmi2OK, "logEvents", "state event at t = %.9g s", t);
                rhs(d, t, d->x, k[0]);
            } else {
                memcpy(k[0], k[6], sizeof k[0]);
            }
        }
#else
        memcpy(k[0], k[6], sizeof k[0]);
#endif
        if (truncated) { h = h_keep; truncated = 0; } else h *= fac;
    }
    d->time = t_end;
    d->h = h;
    d->n_steps += steps;
    d->fresh = 0;
    return fmi2OK;
}

/* -- the FMI 2.0 API ------------------------------------------------------------------- */

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    Instance* c = (Instance*)comp;
    size_t i;
    if (!c) return fmi2Error;
    c->log_events = 0;
    if (on && n == 0) c->log_events = 1;
    for (i = 0; on && i < n; i++)
        if (categories[i] && strcmp(categories[i], "logEvents") == 0) c->log_events = 1;
    return fmi2OK;
}

static void reset_data(Data* d) {
    int i;
    memset(d, 0, sizeof *d);
    for (i = 0; i < NP; i++) d->p[i] = P_DEFAULT[i];
    for (i = 0; i < NW; i++) d->w[i] = W_DEFAULT[i];
    d->tol = 1e-8;
    d->mode = M_INSTANTIATED;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String location, const fmi2CallbackFunctions* cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    Instance* c;
    (void)location; (void)visible;
    if (!cb) return NULL;
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        if (cb->logger)
            cb->logger(cb->componentEnvironment, name ? name : "?", fmi2Error,
                       "logStatusError", "fmi2Instantiate: the GUID %s is not this FMU's "
                       "(%s)", guid ? guid : "(null)", MODEL_GUID);
        return NULL;
    }
    c = (Instance*)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : MODEL_IDENTIFIER_STR);
    c->type = type;
    c->log_events = logging ? 1 : 0;
    reset_data(&c->d);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real t0, fmi2Boolean stop_defined, fmi2Real t_stop) {
    Instance* c = (Instance*)comp;
    (void)stop_defined; (void)t_stop;
    if (!allowed(c, "fmi2SetupExperiment", M_INSTANTIATED)) return fmi2Error;
    if (tol_defined) {
        if (!(tol > 0 && tol < 1))
            return fail(c, "fmi2SetupExperiment: tolerance is %g; it must lie in (0, 1)", tol);
        c->d.tol = tol;
    }
    c->d.time = t0;
    c->d.t_u = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2EnterInitializationMode", M_INSTANTIATED)) return fmi2Error;
    c->d.mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2ExitInitializationMode", M_INIT)) return fmi2Error;
    if (ensure_static(c) != fmi2OK) { c->d.mode = M_ERROR; return fmi2Error; }
    c->d.mode = c->type == fmi2ModelExchange ? M_EVENT : M_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2Terminate", M_EVENT | M_CONT | M_STEP | M_ERROR)) return fmi2Error;
    c->d.mode = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!c) return fmi2Error;
    reset_data(&c->d);
    return fmi2OK;
}

#define AFTER_INIT (M_INIT | M_EVENT | M_CONT | M_STEP | M_TERMINATED | M_ERROR)

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    Instance* c = (Instance*)comp;
    Data* d;
    size_t i;
    if (!allowed(c, "fmi2GetReal", M_INSTANTIATED | AFTER_INIT)) return fmi2Error;
    d = &c->d;
    for (i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= VR_P && r < VR_STATIC) {
            value[i] = r < VR_W ? d->p[r - VR_P] : d->w[W_REAL_INDEX[r - VR_W]];
            continue;
        }
        if (r >= VR_END) return fail(c, "fmi2GetReal: unknown value reference %u", r);
        if (r >= VR_U && r < VR_Y) {
            value[i] = d->u[r - VR_U] + d->du[r - VR_U] * (d->time - d->t_u);
            continue;
        }
        if (d->mode == M_INSTANTIATED)
            return fail(c, "fmi2GetReal: value reference %u is known only from the "
                        "initialisation on", r);
        if (ensure_static(c) != fmi2OK) return fmi2Error;
        if (r < VR_DX) value[i] = d->x[r];
        else if (r < VR_U) { update(d); value[i] = d->xdot[r - VR_DX]; }
        else if (r < VR_P) { update(d); value[i] = d->y[r - VR_Y]; }
        else value[i] = d->xs[r - VR_STATIC];
    }
    return fmi2OK;
}

/* Co-Simulation: the inputs' current values become their values at the current time, so
   that a new value for one input does not shift the others' lines. */
static void rebase_inputs(Data* d) {
    int i;
    for (i = 0; i < NU; i++) d->u[i] += d->du[i] * (d->time - d->t_u);
    d->t_u = d->time;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Instance* c = (Instance*)comp;
    Data* d;
    size_t i;
    if (!allowed(c, "fmi2SetReal", M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP))
        return fmi2Error;
    d = &c->d;
    rebase_inputs(d);
    for (i = 0; i < n; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= VR_U && r < VR_Y) {
            if (!isfinite(value[i]))
                return fail(c, "input %u is %g; inputs must be finite", r, value[i]);
            d->u[r - VR_U] = value[i];
            d->fresh = 0;
        } else if (r >= VR_P && r < VR_STATIC) {
            if (!(d->mode & (M_INSTANTIATED | M_INIT)))
                return fail(c, "fmi2SetReal: parameter %s is fixed once the initialisation "
                            "is over", r < VR_W ? P_NAME[r - VR_P]
                                                : W_NAME[W_REAL_INDEX[r - VR_W]]);
            if (r < VR_W) d->p[r - VR_P] = value[i];
            else d->w[W_REAL_INDEX[r - VR_W]] = value[i];
            d->static_ok = 0;
            d->fresh = 0;
        } else {
            return fail(c, "fmi2SetReal: value reference %u is not an input or a parameter", r);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    (void)vr; (void)value;
    return n == 0 ? fmi2OK : fail((Instance*)comp, "fmi2GetInteger: the FMU has no Integer");
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    (void)vr; (void)value;
    return n == 0 ? fmi2OK : fail((Instance*)comp, "fmi2SetInteger: the FMU has no Integer");
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    Instance* c = (Instance*)comp;
    size_t i;
    if (!allowed(c, "fmi2GetBoolean", M_INSTANTIATED | AFTER_INIT)) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (NB == 0 || (int)vr[i] >= NB)
            return fail(c, "fmi2GetBoolean: unknown value reference %u", vr[i]);
        value[i] = c->d.w[B_INDEX[vr[i]]] > 0.5 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    Instance* c = (Instance*)comp;
    size_t i;
    if (!allowed(c, "fmi2SetBoolean", M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP))
        return fmi2Error;
    for (i = 0; i < n; i++) {
        if (NB == 0 || (int)vr[i] >= NB)
            return fail(c, "fmi2SetBoolean: unknown value reference %u", vr[i]);
        if (!(c->d.mode & (M_INSTANTIATED | M_INIT)))
            return fail(c, "fmi2SetBoolean: parameter %s is fixed once the initialisation "
                        "is over", W_NAME[B_INDEX[vr[i]]]);
        c->d.w[B_INDEX[vr[i]]] = value[i] ? 1.0 : 0.0;
        c->d.static_ok = 0;
        c->d.fresh = 0;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    (void)vr; (void)value;
    return n == 0 ? fmi2OK : fail((Instance*)comp, "fmi2GetString: the FMU has no String");
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    (void)vr; (void)value;
    return n == 0 ? fmi2OK : fail((Instance*)comp, "fmi2SetString: the FMU has no String");
}

/* The FMU state is the plain struct Data: copied, or serialised as its bytes (with a
   size and the GUID's hash in front, checked when read back). */
fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate* state) {
    Instance* c = (Instance*)comp;
    Data* copy;
    if (!allowed(c, "fmi2GetFMUstate", M_INSTANTIATED | AFTER_INIT)) return fmi2Error;
    copy = *state ? (Data*)*state : (Data*)malloc(sizeof(Data));
    if (!copy) return fail(c, "fmi2GetFMUstate: out of memory");
    *copy = c->d;
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2SetFMUstate", M_INSTANTIATED | AFTER_INIT)) return fmi2Error;
    if (!state) return fail(c, "fmi2SetFMUstate: no state given");
    c->d = *(Data*)state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate* state) {
    (void)comp;
    if (state && *state) { free(*state); *state = NULL; }
    return fmi2OK;
}

static unsigned long guid_hash(void) {
    unsigned long h = 5381;
    const char* s;
    for (s = MODEL_GUID; *s; s++) h = h * 33u + (unsigned char)*s;
    return h;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t* size) {
    (void)comp; (void)state;
    *size = sizeof(unsigned long) + sizeof(Data);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size) {
    unsigned long h = guid_hash();
    if (size < sizeof h + sizeof(Data))
        return fail((Instance*)comp, "fmi2SerializeFMUstate: %lu bytes are too few",
                    (unsigned long)size);
    memcpy(bytes, &h, sizeof h);
    memcpy(bytes + sizeof h, state, sizeof(Data));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate* state) {
    Instance* c = (Instance*)comp;
    unsigned long h;
    if (size != sizeof h + sizeof(Data))
        return fail(c, "fmi2DeSerializeFMUstate: %lu bytes are not a state of this FMU",
                    (unsigned long)size);
    memcpy(&h, bytes, sizeof h);
    if (h != guid_hash())
        return fail(c, "fmi2DeSerializeFMUstate: the bytes are the state of another FMU");
    if (!*state) *state = malloc(sizeof(Data));
    if (!*state) return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(*state, bytes + sizeof h, sizeof(Data));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[],
                                        size_t nu, const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return fail((Instance*)comp, "fmi2GetDirectionalDerivative: not provided "
                "(providesDirectionalDerivative is false)");
}

/* -- Model Exchange -------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2EnterEventMode", M_EVENT | M_CONT)) return fmi2Error;
    c->d.mode = M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo* info) {
    Instance* c = (Instance*)comp;
    int changed;
    if (!allowed(c, "fmi2NewDiscreteStates", M_EVENT)) return fmi2Error;
    changed = set_modes(c);
    if (changed) {
        c->d.n_events++;
        if (c->log_events)
            logf_(c, fmi2OK, "logEvents", "state event at t = %.9g s: %d element laws switch",
                  c->d.time, changed);
    }
    info->newDiscreteStatesNeeded = fmi2False;  /* the indicators do not depend on modes */
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2EnterContinuousTimeMode", M_EVENT)) return fmi2Error;
    c->d.mode = M_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_prior,
                                       fmi2Boolean* enter_event, fmi2Boolean* terminate) {
    Instance* c = (Instance*)comp;
    (void)no_prior;
    if (!allowed(c, "fmi2CompletedIntegratorStep", M_CONT)) return fmi2Error;
    *enter_event = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real t) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2SetTime", M_EVENT | M_CONT)) return fmi2Error;
    c->d.time = t;
    c->d.t_u = t;  /* Model Exchange: the inputs are the importer's at every time */
    c->d.fresh = 0;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2SetContinuousStates", M_CONT)) return fmi2Error;
    if (nx != NX) return fail(c, "fmi2SetContinuousStates: nx is %lu; it must be %d",
                              (unsigned long)nx, NX);
    memcpy(c->d.x, x, sizeof c->d.x);
    c->d.fresh = 0;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2GetDerivatives", AFTER_INIT)) return fmi2Error;
    if (nx != NX) return fail(c, "fmi2GetDerivatives: nx is %lu; it must be %d",
                              (unsigned long)nx, NX);
    if (ensure_static(c) != fmi2OK) return fmi2Error;
    update(&c->d);
    memcpy(dx, c->d.xdot, sizeof c->d.xdot);
    return fmi2OK;
}

/* The indicators (m or m/s) with a hysteresis of Z_HYST about their switching point 0:
   an element's law switches on when its indicator rises through +Z_HYST and off when it
   falls through -Z_HYST. So that, after an event, the importer's root finder starts from
   an indicator clearly on its new side: at a located root it may be 0 or a rounding error
   short of it (CVODE then treats it as inactive and misses the next crossing). */
#define Z_HYST 1e-10

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) {
    Instance* c = (Instance*)comp;
    size_t i;
    if (!allowed(c, "fmi2GetEventIndicators", AFTER_INIT)) return fmi2Error;
    if (nz != NZ) return fail(c, "fmi2GetEventIndicators: nz is %lu; it must be %d",
                              (unsigned long)nz, NZ);
    if (ensure_static(c) != fmi2OK) return fmi2Error;
    indicators(&c->d, c->d.time, c->d.x, z);
    for (i = 0; i < nz; i++) z[i] += c->d.m[i] > 0.5 ? Z_HYST : -Z_HYST;
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Instance* c = (Instance*)comp;
    if (!allowed(c, "fmi2GetContinuousStates", AFTER_INIT)) return fmi2Error;
    if (nx != NX) return fail(c, "fmi2GetContinuousStates: nx is %lu; it must be %d",
                              (unsigned long)nx, NX);
    if (ensure_static(c) != fmi2OK) return fmi2Error;
    memcpy(x, c->d.x, sizeof c->d.x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    size_t i;
    (void)comp;
    for (i = 0; i < nx; i++) x[i] = 1.0;
    return fmi2OK;
}

/* -- Co-Simulation --------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t n, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    Instance* c = (Instance*)comp;
    size_t i;
    if (!allowed(c, "fmi2SetRealInputDerivatives", M_INSTANTIATED | M_INIT | M_STEP))
        return fmi2Error;
    rebase_inputs(&c->d);
    for (i = 0; i < n; i++) {
        if (vr[i] < VR_U || vr[i] >= VR_Y)
            return fail(c, "fmi2SetRealInputDerivatives: value reference %u is not an input",
                        vr[i]);
        if (order[i] != 1)
            return fail(c, "fmi2SetRealInputDerivatives: order %d; the FMU interpolates "
                        "inputs linearly (order 1)", (int)order[i]);
        if (!isfinite(value[i]))
            return fail(c, "fmi2SetRealInputDerivatives: the rate of input %u is %g; it "
                        "must be finite", vr[i], value[i]);
        c->d.du[vr[i] - VR_U] = value[i];
    }
    c->d.fresh = 0;
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t n, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)order; (void)value;
    return n == 0 ? fmi2OK : fail((Instance*)comp, "fmi2GetRealOutputDerivatives: not "
                                  "provided (maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real H, fmi2Boolean no_prior) {
    Instance* c = (Instance*)comp;
    fmi2Status st;
    (void)no_prior;
    if (!allowed(c, "fmi2DoStep", M_STEP)) return fmi2Error;
    if (!(H >= 0) || !isfinite(H))
        return fail(c, "fmi2DoStep: the communication step is %g s; it must be >= 0", H);
    if (fabs(t - c->d.time) > 1e-9 * (fabs(t) > 1.0 ? fabs(t) : 1.0))
        return fail(c, "fmi2DoStep: the communication point %.9g s is not the FMU's time "
                    "%.9g s", t, c->d.time);
    c->d.time = t;
    rebase_inputs(&c->d);
    st = cs_integrate(c, t + H);
    if (st != fmi2OK) c->d.mode = M_ERROR;
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return fail((Instance*)comp, "fmi2CancelStep: fmi2DoStep never runs asynchronously");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status* value) {
    (void)s; (void)value;
    return fail((Instance*)comp, "fmi2GetStatus: fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real* value) {
    Instance* c = (Instance*)comp;
    if (s == fmi2LastSuccessfulTime) { *value = c->d.time; return fmi2OK; }
    return fail(c, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is known");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer* v) {
    (void)s; (void)v;
    return fail((Instance*)comp, "fmi2GetIntegerStatus: no integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean* v) {
    (void)s; (void)v;
    return fail((Instance*)comp, "fmi2GetBooleanStatus: no boolean status");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String* v) {
    (void)s; (void)v;
    return fail((Instance*)comp, "fmi2GetStringStatus: no string status");
}
