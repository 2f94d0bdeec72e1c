/*
 * shunt.h - forwards to fq_paper_thermal_20_f_shunt.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 e7949e93db12a0e29aa0d100a4bf6b18cb3bdaaf96c152807924babfa6d699f2
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_20_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_20_f`.
 */
#ifndef FQ_PAPER_THERMAL_20_F_SHUNT_H_FORWARD
#define FQ_PAPER_THERMAL_20_F_SHUNT_H_FORWARD
#include "fq_paper_thermal_20_f_shunt.h"
#endif /* FQ_PAPER_THERMAL_20_F_SHUNT_H_FORWARD */
