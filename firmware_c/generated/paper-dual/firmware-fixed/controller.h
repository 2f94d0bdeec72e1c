/*
 * controller.h - forwards to fq_paper_dual_q_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-dual
 * design.json:       sha256 5d9d265a73b4f98f02fc1bf46b1bebedf6a1ba9238dd963150d1e158256f6e6e
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_dual_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_dual_q` (formats from signal_ranges.json).
 */
#ifndef FQ_PAPER_DUAL_Q_CONTROLLER_H_FORWARD
#define FQ_PAPER_DUAL_Q_CONTROLLER_H_FORWARD
#include "fq_paper_dual_q_controller.h"
#endif /* FQ_PAPER_DUAL_Q_CONTROLLER_H_FORWARD */
