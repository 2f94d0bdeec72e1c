/*
 * fq_plant.h -- the reduced nonlinear panel plant (flutterquell), self-contained C99.
 *
 * The modal equations of flutterquell.design.plant.ReducedPlant, integrated with Newmark-beta
 * (average acceleration by default) and Newton iterations (modified Newton: the step's first
 * tangent is reused while the iteration contracts by THETA_REFRESH or better):
 *
 *     M a + C v + f(y) = 0,   f(y) = c0 + c1 y + c2 (y, y) + c3 (y, y, y)
 *
 * y = q (modal coordinates) for "short" and "voltage"; y = [q, Q] (patch charges appended)
 * for "shunt" (Q integrated, inductor L and resistor R in M and C), "current" and "open"
 * (Q held over the step: Q += dt I for "current").  The quadratic and cubic terms are stored
 * by their symmetric index sets (pairs t <= u, triples s <= t <= u), as numpy.triu_indices
 * orders them.  Every coefficient comes from the reduced model at init (see fq_plant_model);
 * the plant allocates its memory once, in fq_plant_init, and never per step.
 *
 * Units: SI, physical time (s).  Outputs: w, w', w'' at the sensor points (m, m/s, m/s^2) and
 * per patch V (V), Q (C), I (A).  No Python, no globals; one fq_plant per instance.
 */
#ifndef FQ_PLANT_H
#define FQ_PLANT_H

#ifdef __cplusplus
extern "C" {
#endif

/* electrical modes */
#define FQ_PLANT_SHORT 0
#define FQ_PLANT_VOLTAGE 1
#define FQ_PLANT_SHUNT 2
#define FQ_PLANT_CURRENT 3
#define FQ_PLANT_OPEN 4

/* status codes */
#define FQ_PLANT_OK 0
#define FQ_PLANT_NO_CONVERGENCE 1   /* Newton did not converge within max_iter */
#define FQ_PLANT_DIVERGED 2         /* non-finite state, or |x_i| / scale_i > x_limit */
#define FQ_PLANT_BAD_MODEL 3        /* fq_plant_init: inconsistent sizes or parameters */
#define FQ_PLANT_NO_MEMORY 4
#define FQ_PLANT_SINGULAR 5         /* the effective tangent is singular */

/*
 * The model handed over at init (all arrays row-major, copied by fq_plant_init).
 *   N = n + n_patches for shunt/current/open, n otherwise   (polynomial variable y)
 *   m = N for shunt, n otherwise                            (force rows, state size)
 *   npair = N (N + 1) / 2,  nqp = n (n + 1) / 2,  nqt = n (n + 1) (n + 2) / 6
 * The cubic terms act on the modal coordinates alone (the electrical terms of the condensed
 * enthalpy are at most quadratic in the charges), and they derive from a potential, so their
 * tangent is symmetric: each (r, s) pair is computed once.
 */
typedef struct {
    int mode;            /* FQ_PLANT_SHORT ... FQ_PLANT_OPEN */
    int n;               /* modes */
    int n_patches;
    int n_sensors;       /* sensor points (w rows) */
    double dt;           /* s */
    double beta, gamma;  /* Newmark parameters (1/4, 1/2) */
    double rtol;         /* scaled-increment tolerance (1e-10) */
    double theta_refresh;/* contraction above which the tangent is refreshed (0.01) */
    int max_iter;        /* Newton iterations per step (30) */
    double x_limit;      /* divergence: max |x_i| / scale_i beyond this (<= 0: off) */
    const double *c0;    /* (m) constant force at zero patch voltage */
    const double *c1;    /* (m, N) linear term at zero patch voltage */
    const double *c2t;   /* (N, m N) tangent quadratic: S_rs += c2t[t][r N + s] y_t */
    const double *c3s;   /* (nqp, nqp) cubic on the modal block, symmetric in r, s:
                            S_rs = S_sr += c3s[(r,s)][(t,u)] q_t q_u  (r <= s, t <= u < n) */
    const double *c2f;   /* (m, npair) force quadratic: f_r += c2f[r][(t,u)] y_t y_u */
    const double *c3f;   /* (n, nqt) force cubic: f_r += c3f[r][(s,t,u)] q_s q_t q_u (s <= t <= u < n) */
    const double *Kgi;   /* (n_patches, n, n) voltage mode: c1 += V_j Kgi_j */
    const double *bi;    /* (n_patches, n)    voltage mode: c0 -= V_j bi_j; short: I = bi q' */
    const double *Mdiag; /* (m) mass matrix diagonal (1 for q, L for a shunt charge) */
    const double *C;     /* (m, m) damping matrix */
    const double *scale; /* (m) reference magnitude of each state (convergence, divergence) */
    const double *rows;  /* (n_sensors, n) w at each sensor point per modal coordinate */
    const double *Wq;    /* (n_patches, 1 + n + nqp) Q at zero voltage on [1, q, (q_t q_u)_{t<=u}] */
    const double *Cs;    /* (n_patches, n_patches) capacitance at fixed q, F */
    const double *Csinv; /* (n_patches, n_patches) its inverse */
} fq_plant_model;

/* Outputs of the last step (arrays owned by the plant, overwritten by each step). */
typedef struct {
    double t;            /* s */
    double *w, *wd, *wdd;/* (n_sensors) */
    double *V, *Q, *I;   /* (n_patches); I is NaN in voltage mode (not modelled) */
} fq_plant_outputs;

typedef struct {
    int mode, n, np, ns, N, m, npair, nqt, nqp;
    double dt, beta, gamma, rtol, theta_refresh, x_limit;
    int max_iter;
    long k;              /* steps taken since reset */
    double t;            /* s */
    long iterations;     /* Newton iterations since reset */
    int status;          /* last step's status */
    double last_err;     /* last scaled increment of a failed step */
    /* the model (one block) */
    double *c0, *c1, *c2t, *c3s, *c2f, *c3f, *Kgi, *bi, *Mdiag, *C, *scale, *rows, *Wq, *Cs, *Csinv;
    /* held inputs and their effect on the polynomial */
    double *u_held, *c0e, *c1e;
    /* state */
    double *x, *v, *a, *Qh, *Ih;
    /* workspace */
    double *isc, *y, *zp, *zq2, *zt, *A2, *A3, *f, *Keff, *Mc, *xp, *vp, *rc, *d, *dx, *xn, *zq, *Qm, *tmp;
    int *piv;            /* LU pivots (m), then the pair index of (r, s) < n (n n) */
    int *pidx;
    fq_plant_outputs out;
    void *block;         /* the one allocation of doubles */
} fq_plant;

/* Copy the model, allocate everything once.  Returns FQ_PLANT_OK or an error code. */
int fq_plant_init(fq_plant *p, const fq_plant_model *model);
/* Release the memory of fq_plant_init (the struct itself is the caller's). */
void fq_plant_free(fq_plant *p);
/*
 * Start at t = 0 from x0, v0 (m values each; NULL = zero) and patch charges Q0 (n_patches,
 * used by current/open; NULL = the charge at zero voltage); held input zero; the initial
 * acceleration from the equation of motion (zero on a state without inertia).
 */
int fq_plant_reset(fq_plant *p, const double *x0, const double *v0, const double *Q0);
/* Overwrite time and state (x, v, a: m values; Q, I: n_patches, may be NULL). */
void fq_plant_set_state(fq_plant *p, double t, long k, const double *x, const double *v,
                        const double *a, const double *Q, const double *I);
/*
 * One step dt with input u held (n_patches: voltages V for voltage mode, currents A for
 * current mode; ignored otherwise; NULL = zero).  Returns FQ_PLANT_OK or the failure; after
 * a failure the state is that of the previous step.
 */
int fq_plant_step(fq_plant *p, const double *u);
/*
 * nsteps steps with u held (as fq_plant_step); w at sensor 0 after each step into w0 (nsteps
 * values, may be NULL).  Returns FQ_PLANT_OK or the first failure (p->k says where).
 */
int fq_plant_run(fq_plant *p, long nsteps, const double *u, double *w0);
/* Recompute p->out from the current state (done by every successful step and by reset). */
void fq_plant_update_outputs(fq_plant *p);

#ifdef __cplusplus
}
#endif

#endif /* FQ_PLANT_H */
