/*
 * shunt.h - forwards to fq_paper_thermal_20_d_shunt.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 5114c8f5df135bbb2a8aed77bc46efa0b1012af4c07963abe18bd99bb8a6ae64
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_20_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_20_d`.
 */
#ifndef FQ_PAPER_THERMAL_20_D_SHUNT_H_FORWARD
#define FQ_PAPER_THERMAL_20_D_SHUNT_H_FORWARD
#include "fq_paper_thermal_20_d_shunt.h"
#endif /* FQ_PAPER_THERMAL_20_D_SHUNT_H_FORWARD */
