/*
 * controller.h - forwards to fq_paper_thermal_30_f_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_30_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_30_f`.
 */
#ifndef FQ_PAPER_THERMAL_30_F_CONTROLLER_H_FORWARD
#define FQ_PAPER_THERMAL_30_F_CONTROLLER_H_FORWARD
#include "fq_paper_thermal_30_f_controller.h"
#endif /* FQ_PAPER_THERMAL_30_F_CONTROLLER_H_FORWARD */
