/*
 * controller.h - forwards to fq_paper_dual_d_controller.h (the prefixed header of this module; include that one
 * when several generated modules share an include path).
 *
 * case:              paper-dual
 * design.json:       sha256 fd45f3ef37709ef2686cb0bb0d9f342774dbe6f77d3d2afc8e095a0b4ae7ba2a
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_dual_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_dual_d`.
 */
#ifndef FQ_PAPER_DUAL_D_CONTROLLER_H_FORWARD
#define FQ_PAPER_DUAL_D_CONTROLLER_H_FORWARD
#include "fq_paper_dual_d_controller.h"
#endif /* FQ_PAPER_DUAL_D_CONTROLLER_H_FORWARD */
