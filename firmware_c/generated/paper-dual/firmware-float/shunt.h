/*
 * shunt.h - forwards to fq_paper_dual_f_shunt.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-dual
 * design.json:       sha256 be1ed172d710fb06189509d78ebb338f221adb8bf1bf06413c369ec46bc79271
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_dual_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_dual_f`.
 */
#ifndef FQ_PAPER_DUAL_F_SHUNT_H_FORWARD
#define FQ_PAPER_DUAL_F_SHUNT_H_FORWARD
#include "fq_paper_dual_f_shunt.h"
#endif /* FQ_PAPER_DUAL_F_SHUNT_H_FORWARD */
