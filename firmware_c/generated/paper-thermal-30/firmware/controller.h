/*
 * controller.h - forwards to fq_paper_thermal_30_d_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a91dae8a308ac11785041a29716463100cfc799be50ba7f8c7adcf965f9bd033
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_30_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_30_d`.
 */
#ifndef FQ_PAPER_THERMAL_30_D_CONTROLLER_H_FORWARD
#define FQ_PAPER_THERMAL_30_D_CONTROLLER_H_FORWARD
#include "fq_paper_thermal_30_d_controller.h"
#endif /* FQ_PAPER_THERMAL_30_D_CONTROLLER_H_FORWARD */
