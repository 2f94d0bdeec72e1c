/*
 * shunt.h - forwards to fq_paper_thermal_20_q_shunt.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 e7949e93db12a0e29aa0d100a4bf6b18cb3bdaaf96c152807924babfa6d699f2
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_20_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_20_q` (formats from signal_ranges.json).
 */
#ifndef FQ_PAPER_THERMAL_20_Q_SHUNT_H_FORWARD
#define FQ_PAPER_THERMAL_20_Q_SHUNT_H_FORWARD
#include "fq_paper_thermal_20_q_shunt.h"
#endif /* FQ_PAPER_THERMAL_20_Q_SHUNT_H_FORWARD */
