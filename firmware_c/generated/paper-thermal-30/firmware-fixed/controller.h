/*
 * controller.h - forwards to fq_paper_thermal_30_q_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
 */
#ifndef FQ_PAPER_THERMAL_30_Q_CONTROLLER_H_FORWARD
#define FQ_PAPER_THERMAL_30_Q_CONTROLLER_H_FORWARD
#include "fq_paper_thermal_30_q_controller.h"
#endif /* FQ_PAPER_THERMAL_30_Q_CONTROLLER_H_FORWARD */
