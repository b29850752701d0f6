/* The co-simulation tick's glue in C: ticks k0 .. n-1 of afc_hil/loop/master.py's _ticks for a
 * loop whose instruments are of the kinds below, the same arithmetic in the same order as their
 * Python methods (afc_hil/loop/native_tick.py says which loops qualify and builds the plan).
 *
 * Per tick (master.py's module docstring, steps 1-10):
 *   scenario events due at k (Python), y = outputs() (Python),
 *   each sensor: its value y[i] as it is, or an encoder's
 *       count = floor((y[i] - origin) / step + phase),   value = zero + count * step
 *       (OpticalEncoder.read on the rig's copy, .convert on the controller's),
 *   the reference (Python) and its Reference (made anew only when a value object changed),
 *   u = update(k, t, sensors, reference), its diagnostics row and mode (Python),
 *   the DAC's code c = clip(floor((u - lo) / q + 1/2), 0, top) (Dac.read), the rig's volts
 *       lo + c * q (Dac.convert) and the saturation (Saturation.__call__),
 *   the rows to every observer (Python), plant.step(u_applied, dt) (Python).
 * A value the C path does not take (a NaN or an infinity into an instrument, a command that is
 * not a float or an int) goes to the instrument's own Python method, which gives the same
 * number or raises the same error. Built without -ffp-contract (no fused multiply-adds), so every
 * operation rounds as Python's does.
 *
 * afc_native_ticks(plan, k0) -> None; on an exception, plan's status list holds [k, side index].
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define MAX_SENSORS 16

typedef struct {
    Py_ssize_t index;          /* which output */
    int encoder;               /* 0: the value is y[i] as it is; 1: an encoder */
    double origin, step, phase; /* the rig's encoder */
    double zero, step_c;        /* the controller's copy */
    PyObject *read;             /* the rig's encoder.read, for a value the C path does not take */
    PyObject *name;
} Sensor;

typedef struct {
    int dac, sat;
    double c_lo, c_q, c_top;   /* the controller's DAC copy (code) */
    double r_lo, r_q;          /* the rig's DAC (volts) */
    double s_lo, s_hi;         /* the saturation */
    PyObject *code;            /* the controller's Dac.read */
    PyObject *application;     /* the rig's whole chain (raw command, t) -> u_applied */
} Actuator;

enum { SIDE_RIG = 0, SIDE_CONTROLLER = 1, SIDE_OBSERVER = 2 };

static double num(PyObject *seq, Py_ssize_t i) { return PyFloat_AsDouble(PyTuple_GET_ITEM(seq, i)); }

static int parse_sensors(PyObject *list, Sensor *s, Py_ssize_t *n) {
    *n = PyTuple_GET_SIZE(list);
    if (*n > MAX_SENSORS) { PyErr_SetString(PyExc_ValueError, "native tick: too many sensors"); return -1; }
    for (Py_ssize_t j = 0; j < *n; j++) {
        PyObject *e = PyTuple_GET_ITEM(list, j);  /* (name, index, encoder, origin, step, phase, zero, step_c, read) */
        s[j].name = PyTuple_GET_ITEM(e, 0);
        s[j].index = PyLong_AsSsize_t(PyTuple_GET_ITEM(e, 1));
        s[j].encoder = PyObject_IsTrue(PyTuple_GET_ITEM(e, 2));
        s[j].origin = num(e, 3); s[j].step = num(e, 4); s[j].phase = num(e, 5);
        s[j].zero = num(e, 6); s[j].step_c = num(e, 7);
        s[j].read = PyTuple_GET_ITEM(e, 8);
    }
    return PyErr_Occurred() ? -1 : 0;
}

static int parse_actuator(PyObject *e, Actuator *a) {
    /* (dac, sat, c_lo, c_q, c_top, r_lo, r_q, s_lo, s_hi, code, application) */
    a->dac = PyObject_IsTrue(PyTuple_GET_ITEM(e, 0));
    a->sat = PyObject_IsTrue(PyTuple_GET_ITEM(e, 1));
    a->c_lo = num(e, 2); a->c_q = num(e, 3); a->c_top = num(e, 4);
    a->r_lo = num(e, 5); a->r_q = num(e, 6);
    a->s_lo = num(e, 7); a->s_hi = num(e, 8);
    a->code = PyTuple_GET_ITEM(e, 9);
    a->application = PyTuple_GET_ITEM(e, 10);
    return PyErr_Occurred() ? -1 : 0;
}

/* A sensor's value at t (a new reference), from y (a tuple). */
static PyObject *sensor_value(const Sensor *s, PyObject *y, PyObject *t) {
    PyObject *item = PyTuple_GET_ITEM(y, s->index);
    if (!s->encoder) { Py_INCREF(item); return item; }
    if (PyFloat_CheckExact(item)) {
        double x = (PyFloat_AS_DOUBLE(item) - s->origin) / s->step + s->phase;
        if (isfinite(x))  /* + 0.0: a count of -0.0 is Python's int 0, +0.0 */
            return PyFloat_FromDouble(s->zero + (floor(x) + 0.0) * s->step_c);
    }
    /* Not a float, or the count would not be finite: the encoder's own read raises or counts. */
    PyObject *count = PyObject_CallFunctionObjArgs(s->read, item, t, NULL);
    if (count == NULL) return NULL;
    double c = PyFloat_AsDouble(count);  /* an int of |c| < 2**53 here, exact */
    Py_DECREF(count);
    if (c == -1.0 && PyErr_Occurred()) return NULL;
    return PyFloat_FromDouble(s->zero + c * s->step_c);
}

/* The saturation of v (Saturation.__call__: lo if v < lo else hi if v > hi else v). */
static double saturate(const Actuator *a, double v) {
    if (!a->sat) return v;
    return v < a->s_lo ? a->s_lo : (v > a->s_hi ? a->s_hi : v);
}

/* The controller's DAC code of u as a double (Dac.read's floor and clip), or NAN where the C
 * path does not take u (not a float, or a count that is not finite). */
static double dac_code(const Actuator *a, PyObject *u) {
    if (!PyFloat_CheckExact(u)) return NAN;
    double x = (PyFloat_AS_DOUBLE(u) - a->c_lo) / a->c_q + 0.5;
    if (!isfinite(x)) return NAN;
    double c = floor(x) + 0.0;  /* a code of -0.0 is Python's int 0, +0.0 */
    return c < 0.0 ? 0.0 : (c > a->c_top ? a->c_top : c);
}

/* The rig's u_applied (a new reference) for the command: the code's volts (Dac.convert) then the
 * saturation, or the float u saturated; the chain's own Python call for anything else. */
static PyObject *applied(const Actuator *a, double code, PyObject *command, PyObject *t) {
    if (a->dac && !isnan(code)) return PyFloat_FromDouble(saturate(a, a->r_lo + code * a->r_q));
    if (!a->dac && a->sat && PyFloat_CheckExact(command)) return PyFloat_FromDouble(saturate(a, PyFloat_AS_DOUBLE(command)));
    if (!a->dac && !a->sat && a->application == Py_None) { Py_INCREF(command); return command; }  /* no instruments */
    return PyObject_CallFunctionObjArgs(a->application, command, t, NULL);
}

typedef struct {
    PyObject *outputs, *plant_step, *scenario, *plant, *reference, *reference_type, *update, *row_of, *controller;
    PyObject *to_units, *records, *progress, *status, *diag_check, *dt_obj;
    Py_ssize_t ref_index, n_diag, n;
    double dt;
} Plan;

static int parse_plan(PyObject *p, Plan *q) {
    if (!PyTuple_Check(p) || PyTuple_GET_SIZE(p) != 20) {
        PyErr_SetString(PyExc_TypeError, "native tick: the plan is a tuple of 20");
        return -1;
    }
    q->outputs = PyTuple_GET_ITEM(p, 0); q->plant_step = PyTuple_GET_ITEM(p, 1);
    q->scenario = PyTuple_GET_ITEM(p, 2); q->plant = PyTuple_GET_ITEM(p, 3);
    q->reference = PyTuple_GET_ITEM(p, 6); q->reference_type = PyTuple_GET_ITEM(p, 7);
    q->update = PyTuple_GET_ITEM(p, 8); q->row_of = PyTuple_GET_ITEM(p, 9);
    q->controller = PyTuple_GET_ITEM(p, 10); q->n_diag = PyLong_AsSsize_t(PyTuple_GET_ITEM(p, 11));
    q->to_units = PyTuple_GET_ITEM(p, 12); q->ref_index = PyLong_AsSsize_t(PyTuple_GET_ITEM(p, 13));
    q->records = PyTuple_GET_ITEM(p, 14); q->progress = PyTuple_GET_ITEM(p, 15);
    q->n = PyLong_AsSsize_t(PyTuple_GET_ITEM(p, 16)); q->dt_obj = PyTuple_GET_ITEM(p, 17);
    q->dt = PyFloat_AsDouble(q->dt_obj);
    q->status = PyTuple_GET_ITEM(p, 18); q->diag_check = PyTuple_GET_ITEM(p, 19);
    return PyErr_Occurred() ? -1 : 0;
}

/* The reference of this tick as the controller gets it: the last one unless a value object changed. */
static int reference_at(const Plan *q, PyObject *t, PyObject **ref, PyObject *last[3], PyObject **made) {
    PyObject *given = PyObject_CallOneArg(q->reference, t);
    if (given == NULL) return -1;
    *ref = PySequence_Fast(given, "the reference must give (value, rate, accel)");  /* a tuple or a list */
    Py_DECREF(given);
    if (*ref == NULL) return -1;
    if (PySequence_Fast_GET_SIZE(*ref) != 3) {
        PyErr_Format(PyExc_ValueError, "the reference must give (value, rate, accel), got %zd values",
                     PySequence_Fast_GET_SIZE(*ref));
        return -1;
    }
    PyObject **v = PySequence_Fast_ITEMS(*ref);
    if (*made == NULL || v[0] != last[0] || v[1] != last[1] || v[2] != last[2]) {
        PyObject *r = PyObject_CallFunctionObjArgs(q->reference_type, v[0], v[1], v[2], NULL);
        if (r == NULL) return -1;
        Py_XSETREF(*made, r);
        for (int i = 0; i < 3; i++) { Py_INCREF(v[i]); Py_XSETREF(last[i], v[i]); }
    }
    return 0;
}

static PyObject *S_apply, *S_next_tick, *S_mode;

/* Untrack a tuple the collector could never find in a cycle: every item a number, a string or
 * such a tuple (the collector's own rule, CPython's _PyTuple_MaybeUntrack, which it applies at
 * a tuple's first collection). A run's rows stay alive to its end and, with old objects freed
 * every tick, gen 0's count stays under its threshold: left tracked, the run's ~6 500 row
 * tuples were traversed cold in one collection at the recorder's finish (1.5-2.3 ms a run). */
static void untrack_if_atomic(PyObject *tuple) {
    if (!PyTuple_CheckExact(tuple) || !PyObject_GC_IsTracked(tuple)) return;
    for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(tuple); i++) {
        PyObject *v = PyTuple_GET_ITEM(tuple, i);
        if (v == NULL || (PyObject_IS_GC(v) && (!PyTuple_CheckExact(v) || PyObject_GC_IsTracked(v)))) return;
    }
    PyObject_GC_UnTrack(tuple);
}

/* One tick k; returns 0, or -1 with the exception set and *side where it was raised. */
static int tick(const Plan *q, const Sensor *sensors, Py_ssize_t n_sensors, const Actuator *act, Py_ssize_t k,
                long *next_event, PyObject *last[3], PyObject **made, PyObject **y_out, int *side) {
    int rc = -1;
    PyObject *kk = NULL, *t = NULL, *y_raw = NULL, *y = NULL, *values = NULL, *sensors_d = NULL, *ref = NULL;
    PyObject *u = NULL, *diag = NULL, *mode = NULL, *u_applied = NULL, *ref_row = NULL, *control = NULL;
    PyObject *rows = NULL, *y_ref = NULL, *error = NULL, *r = NULL, *command = NULL;

    *side = SIDE_RIG;
    if (PyErr_CheckSignals() < 0) goto done;
    kk = PyLong_FromSsize_t(k);
    t = PyFloat_FromDouble((double)k * q->dt);
    if (kk == NULL || t == NULL) goto done;
    if (k == *next_event) {
        if ((r = PyObject_CallMethodObjArgs(q->scenario, S_apply, kk, q->plant, NULL)) == NULL) goto done;
        Py_CLEAR(r);
        if ((r = PyObject_GetAttr(q->scenario, S_next_tick)) == NULL) goto done;
        *next_event = PyLong_AsLong(r);
        Py_CLEAR(r);
        if (PyErr_Occurred()) goto done;
    }
    if ((y_raw = PyObject_CallNoArgs(q->outputs)) == NULL) goto done;
    Py_INCREF(y_raw);
    Py_XSETREF(*y_out, y_raw);  /* the rig side's outputs, as its measure keeps them */
    if ((y = PySequence_Tuple(y_raw)) == NULL) goto done;
    for (Py_ssize_t j = 0; j < n_sensors; j++)
        if (sensors[j].index >= PyTuple_GET_SIZE(y)) { PyErr_SetString(PyExc_IndexError, "tuple index out of range"); goto done; }
    *side = SIDE_CONTROLLER;
    if ((values = PyTuple_New(n_sensors)) == NULL || (sensors_d = PyDict_New()) == NULL) goto done;
    for (Py_ssize_t j = 0; j < n_sensors; j++) {
        *side = SIDE_RIG;  /* the count is the rig's read (only it can raise); the value, the controller's */
        PyObject *v = sensor_value(&sensors[j], y, t);
        if (v == NULL) goto done;
        *side = SIDE_CONTROLLER;
        PyTuple_SET_ITEM(values, j, v);
        if (PyDict_SetItem(sensors_d, sensors[j].name, v) < 0) goto done;
    }
    if (reference_at(q, t, &ref, last, made) < 0) goto done;
    if ((u = PyObject_CallFunctionObjArgs(q->update, kk, t, sensors_d, *made, NULL)) == NULL) goto done;
    if ((diag = PyObject_CallNoArgs(q->row_of)) == NULL) goto done;
    Py_ssize_t nd = PyObject_Length(diag);
    if (nd < 0) goto done;
    if (nd != q->n_diag) {  /* the Python side's RunError, with its words */
        r = PyObject_CallOneArg(q->diag_check, diag);
        Py_XDECREF(r);
        r = NULL;
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_RuntimeError, "native tick: diagnostics row length");
        goto done;
    }
    if ((mode = PyObject_GetAttr(q->controller, S_mode)) == NULL) goto done;
    /* The DAC's code is the controller's (its own read where C does not take u); its volts and
     * what follows, the rig's. */
    double code = NAN;
    if (act->dac) {
        code = dac_code(act, u);
        if (isnan(code) && (command = PyObject_CallFunctionObjArgs(act->code, u, t, NULL)) == NULL) goto done;
    }
    *side = SIDE_RIG;
    if ((u_applied = applied(act, code, command != NULL ? command : u, t)) == NULL) goto done;
    *side = SIDE_OBSERVER;
    if (q->ref_index >= PyTuple_GET_SIZE(y)) { PyErr_SetString(PyExc_IndexError, "tuple index out of range"); goto done; }
    PyObject *yr = PyTuple_GET_ITEM(y, q->ref_index);
    if ((y_ref = PyObject_CallOneArg(q->to_units, yr)) == NULL) goto done;
    PyObject **rv = PySequence_Fast_ITEMS(ref);  /* a tuple or a list of 3, from reference_at */
    if ((error = PyNumber_Subtract(rv[0], y_ref)) == NULL) goto done;
    if ((ref_row = PyTuple_Pack(5, rv[0], rv[1], rv[2], y_ref, error)) == NULL) goto done;
    if ((control = PyTuple_Pack(3, u, u_applied, mode)) == NULL) goto done;
    if ((rows = PyTuple_Pack(5, y, values, ref_row, control, diag)) == NULL) goto done;
    for (Py_ssize_t i = 0; i < 5; i++) untrack_if_atomic(PyTuple_GET_ITEM(rows, i));
    untrack_if_atomic(rows);
    for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(q->records); i++) {
        if ((r = PyObject_CallFunctionObjArgs(PyTuple_GET_ITEM(q->records, i), t, rows, NULL)) == NULL) goto done;
        Py_CLEAR(r);
    }
    *side = SIDE_RIG;
    if ((r = PyObject_CallFunctionObjArgs(q->plant_step, u_applied, q->dt_obj, NULL)) == NULL) goto done;
    Py_CLEAR(r);
    rc = 0;
done:
    Py_XDECREF(kk); Py_XDECREF(t); Py_XDECREF(y_raw); Py_XDECREF(y); Py_XDECREF(values); Py_XDECREF(sensors_d);
    Py_XDECREF(ref); Py_XDECREF(u); Py_XDECREF(diag); Py_XDECREF(mode); Py_XDECREF(u_applied);
    Py_XDECREF(ref_row); Py_XDECREF(control); Py_XDECREF(rows); Py_XDECREF(y_ref); Py_XDECREF(error);
    Py_XDECREF(r); Py_XDECREF(command);
    return rc;
}

static void set_status(PyObject *status, Py_ssize_t k, int side) {
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyList_SetItem(status, 0, PyLong_FromSsize_t(k));
    PyList_SetItem(status, 1, PyLong_FromLong(side));
    PyErr_Restore(type, value, tb);
}

PyObject *afc_native_ticks(PyObject *plan_obj, long k0) {
    Plan q;
    Sensor sensors[MAX_SENSORS];
    Actuator act;
    Py_ssize_t n_sensors = 0;
    if (S_apply == NULL) {
        S_apply = PyUnicode_InternFromString("apply");
        S_next_tick = PyUnicode_InternFromString("next_tick");
        S_mode = PyUnicode_InternFromString("mode");
        if (S_apply == NULL || S_next_tick == NULL || S_mode == NULL) return NULL;
    }
    if (parse_plan(plan_obj, &q) < 0) return NULL;
    if (parse_sensors(PyTuple_GET_ITEM(plan_obj, 4), sensors, &n_sensors) < 0) return NULL;
    if (parse_actuator(PyTuple_GET_ITEM(plan_obj, 5), &act) < 0) return NULL;
    PyObject *r = PyObject_GetAttr(q.scenario, S_next_tick);
    if (r == NULL) return NULL;
    long next_event = PyLong_AsLong(r);
    Py_DECREF(r);
    if (next_event == -1 && PyErr_Occurred()) return NULL;
    PyObject *last[3] = {NULL, NULL, NULL}, *made = NULL, *y = NULL;
    Py_ssize_t every = q.n / 100 > 1 ? q.n / 100 : 1, k = k0;
    int side = SIDE_RIG, failed = 0;
    for (; k < q.n; k++) {
        if (tick(&q, sensors, n_sensors, &act, k, &next_event, last, &made, &y, &side) < 0) { failed = 1; break; }
        if (q.progress != Py_None && k % every == 0) {
            PyObject *p = PyObject_CallFunction(q.progress, "d", (double)k / (double)q.n);
            if (p == NULL) { side = SIDE_RIG; failed = 1; break; }
            Py_DECREF(p);
        }
    }
    /* The last y measured (the rig side's outputs), for the caller to keep (the list steals it). */
    if (y != NULL) {
        PyObject *type, *value, *tb;
        PyErr_Fetch(&type, &value, &tb);
        PyList_SetItem(q.status, 2, y);  /* steals */
        y = NULL;
        PyErr_Restore(type, value, tb);
    }
    Py_XDECREF(last[0]); Py_XDECREF(last[1]); Py_XDECREF(last[2]); Py_XDECREF(made);
    set_status(q.status, k, side);
    if (failed) return NULL;
    Py_RETURN_NONE;
}
