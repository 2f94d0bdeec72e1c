/*
 * controller.h - forwards to fq_paper_thermal_20_f_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 5a930368ac2d915b809e3bff29e2684018e2a9099fa93dc55d73faddda911171
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_20_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_20_f`.
 */
#ifndef FQ_PAPER_THERMAL_20_F_CONTROLLER_H_FORWARD
#define FQ_PAPER_THERMAL_20_F_CONTROLLER_H_FORWARD
#include "fq_paper_thermal_20_f_controller.h"
#endif /* FQ_PAPER_THERMAL_20_F_CONTROLLER_H_FORWARD */
