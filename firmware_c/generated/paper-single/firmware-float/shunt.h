/*
 * shunt.h - forwards to fq_paper_single_f_shunt.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-single
 * design.json:       sha256 546fca339a6521b9429fe260daa50c9768645925c52f4fb351b1d58c45bbd29a
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_single_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_single_f`.
 */
#ifndef FQ_PAPER_SINGLE_F_SHUNT_H_FORWARD
#define FQ_PAPER_SINGLE_F_SHUNT_H_FORWARD
#include "fq_paper_single_f_shunt.h"
#endif /* FQ_PAPER_SINGLE_F_SHUNT_H_FORWARD */
