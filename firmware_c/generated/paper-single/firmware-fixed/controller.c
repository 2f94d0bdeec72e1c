/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-single
 * design.json:       sha256 c51251730200ecc66515a02b3202fada3cd9bd44377dcd800eba2c0ec5152174
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_single_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_single_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 2068 (8 in fq_paper_single_q_output: innovation 2p, command
 * m(p+1), volts m; 2060 in fq_paper_single_q_update: correction 2n(p+1), prediction 2n(2n+m), predicted
 * reading p(2n+m), predicted command m 2n). See controller.h for the algorithm, the API and the format.
 *
 * Coefficient tables are row-scaled: row j of a table multiplies inputs of fraction bits f_l
 * by integers q_jl = round(a_jl 2^(F_j - f_l)), so every product of the row carries F_j
 * fraction bits, the 64-bit sum is exact and cannot overflow (|q_jl| <= 2^62 / (n 2^31) for
 * n terms), and the row's _SHIFT entry (F_j minus the output's fraction bits) rounds it to
 * the output format (codegen/fixed_point.py).
 */
#include "fq_paper_single_q_controller.h"
#define FQ_INTEGER_ONLY
#include "fq_util.h"

const char fq_paper_single_q_design_sha256[65] = "c51251730200ecc66515a02b3202fada3cd9bd44377dcd800eba2c0ec5152174";
const char fq_paper_single_q_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * RY: the unit coefficient of d = y - y_offset in each innovation row's scaling (a power of two);
 * r = RY d + RYP yp.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_RY[FQ_PAPER_SINGLE_Q_NY] = {
    1073741824, 1073741824
};

/*
 * RYP: minus the unit coefficient of the predicted reading yp in each innovation row's scaling.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_RYP[FQ_PAPER_SINGLE_Q_NY] = {
    -536870912, -536870912
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_R_SHIFT[FQ_PAPER_SINGLE_Q_NY] = {
    25u, 27u
};

/*
 * UP: the unit coefficient of the predicted command up in each command row's scaling (a power of two).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_UP[FQ_PAPER_SINGLE_Q_NU] = {
    536870912
};

/*
 * NKM: -K M (the LQR gain times the estimator gain, design.json active.lqr.K and
 * active.observer.M, product in double), m x p, row-scaled; u = sat(UP up + NKM r) = sat(-K xh).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_NKM[FQ_PAPER_SINGLE_Q_NU * FQ_PAPER_SINGLE_Q_NY] = {
    /* row 0 */
    21028036, -155343562
};

/*
 * U_SHIFT: rounding shift of each command sum to the format of u.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_U_SHIFT[FQ_PAPER_SINGLE_Q_NU] = {
    23u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_ZX[FQ_PAPER_SINGLE_Q_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    268435456, 536870912, 536870912, 536870912, 536870912, 268435456, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 268435456, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_M[FQ_PAPER_SINGLE_Q_NX * FQ_PAPER_SINGLE_Q_NY] = {
    /* row 0 */
    89248448, 337362143,
    /* row 1 */
    128915653, -298523650,
    /* row 2 */
    113273412, -64041477,
    /* row 3 */
    35061067, 90334933,
    /* row 4 */
    153649492, 196824159,
    /* row 5 */
    12621406, 157914698,
    /* row 6 */
    -30768032, 261683040,
    /* row 7 */
    -168339111, -158903694,
    /* row 8 */
    75742321, -318306494,
    /* row 9 */
    46561349, 192758389,
    /* row 10 */
    -113611787, 177612444,
    /* row 11 */
    163898391, -273434478,
    /* row 12 */
    -49740933, -309328264,
    /* row 13 */
    129664276, 533929040,
    /* row 14 */
    154601920, 310893137,
    /* row 15 */
    -118861362, -270994696,
    /* row 16 */
    -127813030, -434126769,
    /* row 17 */
    43939819, -501964712,
    /* row 18 */
    -114574404, -496173457,
    /* row 19 */
    130104951, 479936624,
    /* row 20 */
    -133541193, 320110827,
    /* row 21 */
    39154648, 359502205,
    /* row 22 */
    129484348, 24101534,
    /* row 23 */
    -8482141, -163848202,
    /* row 24 */
    -147506512, 494242031,
    /* row 25 */
    143754769, 512198972,
    /* row 26 */
    -450193664, -252937242,
    /* row 27 */
    -106773436, 358789432,
    /* row 28 */
    121954296, -606871098,
    /* row 29 */
    -182476007, -566398236,
    /* row 30 */
    5128161, -667166141,
    /* row 31 */
    290866379, -383008481,
    /* row 32 */
    -182700656, 47645944,
    /* row 33 */
    -46928237, -602134818,
    /* row 34 */
    -82069204, -342606368,
    /* row 35 */
    17199161, -360155538,
    /* row 36 */
    288049430, -589577173,
    /* row 37 */
    115257703, 219710401,
    /* row 38 */
    -81879182, 553284535,
    /* row 39 */
    196504912, 428957726,
    /* row 40 */
    -3761568, -100807905,
    /* row 41 */
    62423132, -472095455
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_Z_SHIFT[FQ_PAPER_SINGLE_Q_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u,
    29u, 29u, 29u, 29u, 29u, 28u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u,
    29u, 29u, 28u, 28u, 29u, 28u, 29u, 29u, 29u, 29u
};

/*
 * YC: C (design.json active.discrete_model.C), p x 2n, row-scaled for the predicted reading
 * yp = YC xp + YD u (computed by the update for the next output).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_YC[FQ_PAPER_SINGLE_Q_NY * FQ_PAPER_SINGLE_Q_NX] = {
    /* row 0 */
    49396167, 36168824, 21746491, -9356449, 11080363, -9099199,
    -10067260, 7214267, -5430098, -599, 6419518, -3014548,
    -1926090, -4711730, -946534, 1574370, 989429, -715003,
    3886689, -3434861, 7471181, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    /* row 1 */
    26488342, -12143393, -15630688, 6871066, 5234098, -2141671,
    4002220, -1514170, -1370573, -3372077, -1320410, 658939,
    -1898104, -2596710, -925684, -208690, 52336, 992118,
    455830, -399094, -1904383, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0
};

/*
 * YD: D (design.json active.discrete_model.D), p x m, in the predicted-reading rows' scaling.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_YD[FQ_PAPER_SINGLE_Q_NY * FQ_PAPER_SINGLE_Q_NU] = {
    /* row 0 */
    0,
    /* row 1 */
    0
};

/*
 * YP_SHIFT: rounding shift of each predicted-reading sum to the format of yp.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_YP_SHIFT[FQ_PAPER_SINGLE_Q_NY] = {
    28u, 27u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; up = NK xp.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_NK[FQ_PAPER_SINGLE_Q_NU * FQ_PAPER_SINGLE_Q_NX] = {
    /* row 0 */
    -7756887, 9686230, 2187563, 7945855, -2005690, 1452498,
    -205443, -395315, -755390, -789828, -568013, 55878,
    205861, -140592, -185674, -647079, -670488, 1021765,
    363748, -1443587, -2065241, -19695235, 30474610, 18233438,
    496822, 2087200, 2232765, 3432756, 2463233, 2492260,
    2797234, 2511875, -1210888, -2409405, -4298701, 1306538,
    -1768292, -1283896, 2901327, 1254861, -3523777, -1556388
};

/*
 * K_SHIFT: rounding shift of each predicted-command sum to the format of up.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_K_SHIFT[FQ_PAPER_SINGLE_Q_NU] = {
    27u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_VQ[FQ_PAPER_SINGLE_Q_NU] = {
    2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_V_SHIFT[FQ_PAPER_SINGLE_Q_NU] = {
    30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_AB[FQ_PAPER_SINGLE_Q_NX * (FQ_PAPER_SINGLE_Q_NX + FQ_PAPER_SINGLE_Q_NU)] = {
    /* row 0 */
    33530932, -39769, -20272, -1801, -1665, 655,
    -7209, 2658, 6515, -380, 265, -96,
    -32, 156, 175, 9, 34, 257,
    11, 83, 1176, 1714865, -2694, -1974,
    572, -1062, -150, -583, 170, 742,
    -200, -188, 89, 164, 204, -6,
    77, 23, -25, -14, 188, 338,
    3145,
    /* row 1 */
    158931, 33409475, 6261, 114735, -39350, 23101,
    5955, 1236, -1139, 3002, 11431, 5437,
    -682, -11480, 801, -571, -663, 791,
    134, -1599, 7, 2732, 6846333, 152,
    3812, -2912, 1803, -861, 697, 626,
    -257, 848, 383, -116, -1360, 601,
    -166, -48, 119, 82, -678, -768,
    339,
    /* row 2 */
    81029, -6403, 33378386, -49383, -58659, 11905,
    4099, -916, -709, 1044, -3938, -7688,
    -1564, -7976, 793, -321, -131, 734,
    101, -907, 647, 793, -712, 6844592,
    -1854, -4184, 605, 717, 843, 781,
    1359, -227, -418, -205, -1042, -87,
    180, -168, 694, 148, -446, -316,
    -4595,
    /* row 3 */
    6949, -114733, 49358, 33013761, -4699, 1418,
    85815, 16070, -14831, -14026, 1809, 867,
    562, 2648, 11377, 399, -5730, -10061,
    143, -1380, -9444, 1380, -8050, 3038,
    3408886, -807, -46, 5883, 2207, -2253,
    -1976, -274, 19, -122, 506, 1543,
    219, -389, -2651, 181, 284, -2574,
    22141,
    /* row 4 */
    27575, 157392, 234604, 19388, 32908833, 3179,
    7687, 52295, 89923, -28384, -2938, -5720,
    -4180, -10583, -7246, -3522, 5031, -11536,
    -7328, 9390, 42923, -3309, 9865, 15327,
    -309, 6811715, 688, 864, 7089, 11882,
    -4012, 18, -804, -2213, -2294, -862,
    -1384, 370, -2850, -870, 2584, 12079,
    -63514,
    /* row 5 */
    -41230, -369701, -190105, -23538, -12152, 32796034,
    -2359, 85696, -132013, 12847, -9645, -5766,
    3940, 8962, -7004, -1593, -1441, -18269,
    -2765, -8254, -38519, -3806, -21683, -16316,
    -1948, 1049, 6802944, -1718, 11591, -18135,
    852, -77, -1143, 369, 1521, 106,
    -2086, -73, -5359, -275, -2853, -10440,
    -61031,
    /* row 6 */
    115653, -23211, -16775, -343306, -7678, 650,
    32408973, 2329, -12957, -3565, 109281, 64515,
    -6051, -17605, 884, 662, 293, 4880,
    10763, 25421, -3629, 1616, -6628, 588,
    -11728, -188, -344, 6777256, -202, -2687,
    1106, 7479, 4465, -1680, -2751, -852,
    160, -37, 1853, 1372, 7308, 53,
    -10809,
    /* row 7 */
    -169667, -19818, 13497, -257167, -208948, -85662,
    -9613, 32086705, -3216, 3761, 4747, 202552,
    21391, 61354, -1890, -8532, 5918, 3369,
    7187, -2265, 7463, -4432, 2830, 8605,
    -8781, -14468, -5944, -1699, 13509522, 2758,
    2430, 52, 13940, 5695, 8690, 300,
    -1762, 8, 2999, 2124, -912, -672,
    -43635,
    /* row 8 */
    -416618, 17038, 9930, 237227, -359308, 131945,
    52888, 2560, 32009469, -8674, 67338, -116547,
    -21122, 147751, -24795, 1627, 4256, -2261,
    1842, 15465, -5870, -8309, 7371, 7642,
    7247, -25493, 9020, 1809, 3548, 13498989,
    -41, 5086, -7639, -5017, 20738, -2866,
    982, -72, 166, 447, 2858, -5006,
    -52119,
    /* row 9 */
    25164, -46948, -18397, 224369, 113530, -12732,
    13725, -3902, 8703, 31626807, -33875, -45297,
    60296, -20615, -4200, -364, 3076, -6574,
    2184, 8779, -2900, -739, -8499, 8351,
    7475, 7544, -1325, 4116, 1371, 2342,
    13447731, -2172, -3155, 17050, -2757, -1654,
    -155, -348, -165, 720, 1898, -667,
    -71987,
    /* row 10 */
    -14496, -183290, 62984, -27332, 11872, 9354,
    -437104, -4659, -67328, 33899, 31204870, 15022,
    242, 3340, 118973, 21268, -71195, -48399,
    -5331, 5799, 20208, -3490, -11531, 4998,
    -4083, 1684, 1222, -30138, -1186, -8345,
    4978, 6694265, 1396, 2123, 53, 16551,
    5097, -4960, -14424, -1769, -2378, 5585,
    -144796,
    /* row 11 */
    4143, -86994, 122604, -13205, 23330, 6181,
    -257944, -202483, 116485, 45246, -15845, 30753041,
    662, -12326, -31105, -8192, -90458, -152869,
    3849, 18217, -22206, 1570, -5810, 10137,
    -771, -21, -312, -17619, -27855, 16784,
    6160, -732, 6661855, 1768, -1594, -4794,
    -1379, -6235, -42776, 27, 4112, -6709,
    43563,
    /* row 12 */
    4956, 43511, 99570, -34939, 67601, -15374,
    96917, -85420, 84205, -241384, -1468, -3965,
    30416115, -14773, -21042, -4477, 168619, -127194,
    -25924, 9177, -22917, 2792, 4098, 10349,
    -3377, 464, -1759, 6603, -12160, 13175,
    -32423, 1945, 1307, 26556723, -811, -3452,
    -519, 11692, -37025, -5019, -2254, -6043,
    73293,
    /* row 13 */
    -44910, 733478, 510521, -169956, 171384, -35743,
    282208, -245739, -590953, 82434, -13537, 49987,
    14658, 29861969, 36212, 5746, -29001, 32717,
    2736, 64872, 388701, 4934, 57193, 36779,
    -3624, 5229, -1896, 16895, -32981, -80058,
    11722, -1746, 3671, 6510, 13204266, 5458,
    1608, -2148, 7497, 485, 20508, 109702,
    449726,
    /* row 14 */
    -43653, -56154, -48437, -727900, 115303, 27058,
    -10168, 6737, 99254, 17858, -475934, 124516,
    21228, -36054, 29380159, -11867, -3138, -8554,
    80362, 244005, -83766, -1689, 11431, -9451,
    -25429, 9005, 3956, -8329, 3138, 15880,
    -1761, -32703, 7644, 4802, -4558, 13136317,
    -4405, -135, -3558, 12508, 66664, -26237,
    -85621,
    /* row 15 */
    -17698, 147357, 74943, -105908, 228159, 28735,
    -41717, 135031, -26558, 5767, -338377, 129034,
    17412, -22949, 47418, 29164341, 9211, 48709,
    -183602, 210688, -46447, 4340, 9600, 21860,
    -233, 9279, -4447, -3229, 23292, 517,
    367, -26504, 12450, 7680, -3150, 4364,
    26215495, 640, 13375, -25002, 63342, -17109,
    522632,
    /* row 16 */
    -11354, 41258, 14088, 366590, -80688, 5827,
    -6432, -23341, -16343, -10140, 284786, 361772,
    -168631, 28944, 3262, -2284, 28669176, 4359,
    9631, 56071, 13980, 1092, 2729, -8871,
    12849, -5201, 506, -1336, -6359, -5121,
    -5802, 19590, 25200, -46777, 3750, 620,
    -635, 6517303, -374, 744, 16436, 5751,
    100008,
    /* row 17 */
    -62872, -51576, -49899, 643156, 183913, 73385,
    -81276, -15920, 9412, 24969, 194120, 611667,
    127578, -32477, 8851, -12189, -4474, 28053016,
    12845, 5812, 18651, -2564, -5089, 4135,
    23194, 14003, 4769, -3664, 1817, 2847,
    6689, 12478, 42102, 33772, -5304, 646,
    -3441, -707, 25899973, 3659, 2419, 3137,
    -135412,
    /* row 18 */
    -1673, -9509, -8764, -11463, 116652, 10923,
    -171433, -30239, -7629, -9493, 22990, -14787,
    26569, -2717, -80971, 45831, -9234, -13900,
    27393749, -20061, -4956, -518, 1304, 3500,
    2079, 9176, 963, -12785, 179, -313,
    304, -408, -2016, 4627, -275, -10000,
    13080, -942, -174, 12858395, -3061, -2763,
    -24990,
    /* row 19 */
    -28249, 104383, 59571, 83376, -150399, 33255,
    -407342, 9541, -60776, -34742, -18783, -72788,
    -7949, -65329, -243724, -52951, -56218, -5927,
    19096, 26626881, -24877, 2033, 3633, 1141,
    7987, -10491, 1763, -27263, 780, -11209,
    -5872, -5171, -5997, -6900, -7936, -34755,
    -13695, -3745, -869, 3953, 25505000, -5322,
    332390,
    /* row 20 */
    -301900, 3358, -39142, 603475, -687941, 154094,
    54020, -26844, 28037, 11245, -81166, 89026,
    22826, -389029, 84323, 11860, -14486, -18284,
    5498, 24212, 26326228, -5034, -11497, -10259,
    21250, -47018, 10917, 7816, -9003, -2598,
    1830, -5684, 5694, 6697, -53719, 10397,
    2306, -561, -7187, 91, 8473, 25418935,
    134874,
    /* row 21 */
    -919833, -1551528, -790715, -71256, -63669, 25674,
    -279329, 103056, 252325, -14424, 10988, -4308,
    -1506, 5615, 6765, 202, 1103, 10000,
    526, 2555, 44087, 33424739, -158065, -104011,
    21081, -43621, -4979, -32295, 13671, 46182,
    -8798, -6943, 3319, 6183, 8351, 223,
    3045, 941, 396, -524, 7696, 19260,
    123203,
    /* row 22 */
    1549440, -1415743, 60226, 1115720, -382529, 224352,
    58388, 11955, -11367, 29294, 109987, 52268,
    -6545, -109914, 7272, -5421, -6392, 7417,
    1191, -14874, 354, 39884, 33256212, 3537,
    56236, -41468, 25246, -6397, 7605, 5325,
    -498, 12036, 5526, -2032, -20801, 6359,
    -2364, -682, 2184, 885, -8653, -7427,
    3101,
    /* row 23 */
    789736, -63087, -1717647, -480189, -570080, 115697,
    39304, -9180, -7255, 9602, -37935, -73993,
    -15038, -76272, 7739, -3190, -821, 6732,
    771, -8407, 6233, 14485, -9092, 33228910,
    -26275, -60283, 9853, 8332, 7581, 7115,
    13895, -3509, -6607, -4056, -15389, -320,
    1317, -1664, 7683, 1490, -5509, -2215,
    -44938,
    /* row 24 */
    135253, -2231642, 959503, -10530510, -89941, 26873,
    1660442, 310383, -286496, -270263, 35567, 17027,
    10885, 50511, 216654, 7461, -108720, -190312,
    2378, -26569, -176956, 28011, -233264, 92068,
    32846184, -18800, 23, 171543, 64279, -63530,
    -57029, -4105, 962, -875, 13322, 44948,
    5300, -11311, -77860, 3677, 1840, -74566,
    431053,
    /* row 25 */
    267576, 1529506, 2279622, 190251, -6284620, 31627,
    74413, 505169, 868186, -273332, -28012, -54400,
    -39850, -100432, -69125, -33292, 47622, -109167,
    -69138, 87957, 401239, -29887, 148515, 227415,
    257, 32752238, 7767, 10948, 103709, 175305,
    -57821, -788, -9693, -26996, -29229, -13151,
    -18048, 5244, -42806, -13239, 37300, 173024,
    -617995,
    /* row 26 */
    -401519, -3590381, -1845721, -232981, -114259, -7374162,
    -21978, 826825, -1273526, 124069, -93880, -53478,
    38080, 85612, -67649, -14283, -13552, -172143,
    -26160, -77048, -360104, -40432, -334310, -222072,
    -22915, 6236, 32629461, -17426, 169599, -264016,
    16836, -3984, -12960, 8841, 20681, -3657,
    -22247, -1174, -75910, -4481, -38393, -151397,
    -593362,
    /* row 27 */
    1121566, -224799, -163448, -3321802, -73913, 6378,
    -11118805, 21897, -123642, -34475, 1047487, 617038,
    -57696, -167486, 9356, 6318, 2209, 45049,
    101230, 237413, -34999, 25339, -72042, 58,
    -171185, -4373, -3112, 32250840, -438, -34628,
    8328, 108836, 64691, -24288, -38303, -7610,
    2429, -276, 24250, 20341, 103923, -4359,
    -105858,
    /* row 28 */
    -821628, -94470, 65424, -1241990, -1008271, -413212,
    -47371, -7110106, -16456, 18042, 22858, 966951,
    102030, 291316, -9388, -40533, 27995, 14487,
    32911, -10308, 36411, -28555, 10415, 43946,
    -64057, -105060, -43124, -9860, 31925303, 12221,
    13015, 1048, 101128, 41794, 62369, 795,
    -14172, 1018, 16553, 12574, -5869, 1827,
    -210259,
    /* row 29 */
    -2016529, 82094, 47194, 1144522, -1733184, 636101,
    256328, 11295, -7483371, -41273, 322174, -556036,
    -100666, 701734, -117262, 7655, 20361, -10349,
    8502, 72704, -24757, -57683, 38547, 38624,
    54957, -183591, 65756, 17642, 17963, 31848406,
    -3076, 35818, -56332, -38295, 149294, -22053,
    5814, 362, -664, 2760, 24018, -27720,
    -250467,
    /* row 30 */
    121515, -226560, -88511, 1080657, 546545, -61211,
    66119, -18626, 42024, -9314292, -161547, -215804,
    286474, -97684, -19446, -1729, 15578, -31479,
    9828, 41033, -13674, -2511, -48954, 37233,
    54950, 55505, -8536, 22184, 5309, 14231,
    31472875, -16139, -22783, 122433, -20158, -9349,
    -987, -1139, -5211, 4170, 14939, -5138,
    -347870,
    /* row 31 */
    -142204, -1765274, 606942, -262003, 115599, 89172,
    -4190011, -44390, -643283, 323670, -22662189, 139020,
    2253, 31185, 1122091, 200700, -668758, -452724,
    -48164, 58264, 186834, -34876, -172842, 69392,
    -43940, 20263, 14920, -437493, -14534, -125566,
    70662, 31045979, 18357, 20754, 2729, 238548,
    77398, -71368, -202890, -20440, -14731, 80234,
    -1395925,
    /* row 32 */
    38469, -835619, 1178302, -124432, 223517, 60293,
    -2465727, -1932506, 1111656, 430483, -154014, -26956677,
    5201, -115312, -292794, -77309, -847594, -1427335,
    36144, 168466, -205204, 15449, -85266, 138933,
    -9620, 7669, -877, -256368, -404177, 239806,
    89607, -12439, 30582696, 17763, -23490, -66799,
    -24210, -89970, -613732, 2816, 63494, -93657,
    419599,
    /* row 33 */
    12075, 104753, 238934, -84105, 161024, -36538,
    231256, -203466, 200398, -573799, -3300, -10390,
    -7534436, -34690, -49253, -10582, 394256, -296066,
    -59660, 22307, -52932, 6811, 13545, 33220,
    -9589, 6820, -5513, 24018, -43608, 45795,
    -118485, 4545, 2774, 30252166, -4417, -11780,
    -2749, 42080, -131013, -16301, -2231, -22047,
    176436,
    /* row 34 */
    -206063, 3509093, 2441818, -808144, 817062, -169646,
    1342523, -1168086, -2805625, 390688, -65241, 237515,
    69230, -17684385, 169939, 26852, -135375, 152167,
    12714, 298347, 1787320, 21767, 398267, 262706,
    -31721, 54144, -15122, 128754, -241152, -583199,
    83946, -10678, 26019, 41005, 29710850, 38234,
    11524, -15113, 57664, 3223, 141007, 781807,
    2155533,
    /* row 35 */
    -209021, -264208, -231439, -3464721, 548219, 128396,
    -46262, 31144, 471327, 84838, -2244325, 584816,
    99727, -168117, -19935609, -55599, -14197, -39112,
    370097, 1121545, -383489, -9918, 45068, -53361,
    -183327, 62615, 23472, -41411, 17243, 109549,
    -2315, -236651, 57481, 37199, -33847, 29224584,
    -28990, -1159, -22597, 86420, 480248, -180643,
    -406590,
    /* row 36 */
    -41855, 352308, 178757, -252462, 542079, 68742,
    -98291, 318930, -62321, 13396, -796204, 302429,
    40549, -53581, 109877, -10469818, 21484, 112614,
    -423300, 482613, -105670, 9980, 35515, 58506,
    -5068, 41576, -8131, -11233, 78443, -3260,
    1839, -91827, 40554, 24131, -11368, 18344,
    29015897, 2301, 48165, -90208, 220905, -56099,
    1247621,
    /* row 37 */
    -107834, 386058, 137816, 3477668, -765019, 55759,
    -71650, -222505, -154281, -90063, 2674692, 3389721,
    -1577135, 269267, 31147, -21106, -46476002, 38675,
    89793, 512788, 126209, 9426, 39933, -79424,
    184945, -77082, 6817, -15189, -76498, -59836,
    -61766, 283061, 362360, -673331, 55197, 8130,
    -9107, 28501286, 2142, 13590, 231010, 73095,
    952053,
    /* row 38 */
    -149209, -124374, -116467, 1520162, 434378, 173381,
    -194084, -39116, 23140, 58016, 454343, 1427884,
    297487, -75402, 20665, -28215, -10730, -13041426,
    28674, 13186, 42547, -7428, -16551, 5556,
    82572, 48962, 17601, -15720, 1480, 8415,
    20080, 46137, 151841, 123456, -18072, 3038,
    -12276, -2062, 27892126, 10768, 7644, 13689,
    -321182,
    /* row 39 */
    -8005, -44285, -40583, -52079, 549230, 51289,
    -804109, -142036, -35795, -45013, 108292, -68726,
    123915, -12459, -374250, 211215, -41885, -64917,
    -29099563, -92581, -21602, -2523, 4517, 15044,
    8841, 63443, 6417, -89852, -9590, -4104,
    -1868, 2054, -12030, 40087, -2220, -74801,
    92905, -5994, -10401, 27236822, -28132, -16266,
    -117575,
    /* row 40 */
    -66266, 244433, 139205, 198360, -352647, 77692,
    -951654, 22601, -141584, -80800, -41445, -169249,
    -17854, -150560, -559839, -121604, -128630, -13473,
    42664, -16292629, -56597, 4173, 17564, 7833,
    22425, -37701, 7021, -99306, 3497, -36840,
    -19786, -13704, -20369, -18879, -29852, -123347,
    -50294, -13593, -4052, 12482, 26478821, -20960,
    781482,
    /* row 41 */
    -708777, 1663, -96109, 1411925, -1609965, 360419,
    124701, -61168, 67978, 25763, -188536, 205554,
    52600, -894772, 193433, 27252, -33302, -41589,
    12847, 54123, -16971954, -18377, -26856, -27602,
    76076, -170086, 38993, 22984, -25696, -1091,
    6211, -20354, 21024, 23549, -192837, 38847,
    9487, -2561, -23075, 1172, 28010, 26174945,
    315335
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_AB_SHIFT[FQ_PAPER_SINGLE_Q_NX] = {
    25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u,
    24u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u,
    25u, 25u, 26u, 25u, 25u, 26u, 25u, 25u, 25u, 25u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_y_offset[FQ_PAPER_SINGLE_Q_NY] = {
    0, 0
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range) in
 * the reading's format (nearest code, at most 2^31: then every code is in range); |y| beyond
 * it is invalid. Each reading's format reaches at least 2 x its range
 * (manifest.json fixed_point.input_full_scale): a reading beyond the range is caught here
 * before it saturates.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int64_t fq_paper_single_q_y_range[FQ_PAPER_SINGLE_Q_NY] = {
    INT64_C(687194767), INT64_C(687194767)
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_u_max[FQ_PAPER_SINGLE_Q_NU] = {
    1073741824
};

/* the limit of a state or reading row: full scale (fq_rows_q clamps every row to a limit) */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_full_scale[1] = { INT32_MAX };

FQ_PAPER_SINGLE_Q_CODE_SECTION void fq_paper_single_q_init(fq_paper_single_q_state *s)
{
    fq_paper_single_q_reset(s);
}

/* zero estimate and held command, so yp = 0 and up = 0 (the faults and counters are kept) */
static void fq_paper_single_q_zero_estimate(fq_paper_single_q_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_SINGLE_Q_NX + FQ_PAPER_SINGLE_Q_NU); j++) {
        s->z[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_SINGLE_Q_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_SINGLE_Q_NU; j++) {
        s->u_prev[j] = 0;
        s->up[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_SINGLE_Q_NY; j++) {
        s->yp[j] = 0;
        s->r[j] = 0;
    }
}

FQ_PAPER_SINGLE_Q_CODE_SECTION void fq_paper_single_q_reset(fq_paper_single_q_state *s)
{
    uint32_t i;
    fq_paper_single_q_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings (in.valid and the range): .invalid, the run counters, sensor fault bits */
static unsigned int fq_paper_single_q_check_inputs(fq_paper_single_q_state *s, const fq_paper_single_q_inputs *in, fq_paper_single_q_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
        const int64_t y = (int64_t)in->y[i];
        const unsigned int flagged = ((unsigned int)in->valid >> i) & 1u;
        if ((flagged == 0u) || (y > fq_paper_single_q_y_range[i]) || (y < -fq_paper_single_q_y_range[i])) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_SINGLE_Q_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_SINGLE_Q_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_SINGLE_Q_RAMFUNC void fq_paper_single_q_output(fq_paper_single_q_state *s, const fq_paper_single_q_inputs *in, fq_paper_single_q_outputs *out)
{
    unsigned int w = fq_paper_single_q_check_inputs(s, in, out);
    unsigned int clip = 0u;
    uint32_t i;
    fq_paper_single_q_q *r = s->r;                /* innovation (zero when the sample is dropped) */
    fq_paper_single_q_q *z = s->z;                /* [xh; u]: the command here, the corrected estimate in the update */

    for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
        r[i] = 0;
    }
    if ((w == 0u) && (out->invalid == 0u)) {
        /* r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update (RYP = -1 scaled) */
        for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
            const fq_paper_single_q_q d = fq_satf_q((int64_t)in->y[i] - (int64_t)fq_paper_single_q_y_offset[i], INT32_MAX, &clip);
            const int64_t acc = ((int64_t)fq_paper_single_q_RY[i] * (int64_t)d) + ((int64_t)fq_paper_single_q_RYP[i] * (int64_t)s->yp[i]);
            r[i] = fq_satf_q(fq_rshift_q(acc, fq_paper_single_q_R_SHIFT[i]), INT32_MAX, &clip);
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (NKM = -K M; r = 0: u = sat(up)) */
    {
        unsigned int at_limit = 0u;
        fq_rows_q(&z[FQ_PAPER_SINGLE_Q_NX], FQ_PAPER_SINGLE_Q_NU, fq_paper_single_q_NKM, r, FQ_PAPER_SINGLE_Q_NY, fq_paper_single_q_UP, s->up, 1u, 1u,
                  fq_paper_single_q_U_SHIFT, fq_paper_single_q_u_max, 1u, &at_limit);
        if (at_limit != 0u) {
            w |= FQ_PAPER_SINGLE_Q_STATUS_CMD_SAT;
        }
    }
    if ((w & FQ_PAPER_SINGLE_Q_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_single_q_zero_estimate(s);
        for (i = 0u; i < FQ_PAPER_SINGLE_Q_NU; i++) {
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        for (i = 0u; i < FQ_PAPER_SINGLE_Q_NU; i++) {
            const fq_paper_single_q_q u = z[FQ_PAPER_SINGLE_Q_NX + i];
            out->u[i] = u;
            out->volts[i] = fq_satf_q(fq_rshift_q((int64_t)fq_paper_single_q_VQ[i] * (int64_t)u, fq_paper_single_q_V_SHIFT[i]),
                                      INT32_MAX, &clip);
        }
        if (clip != 0u) {
            w |= FQ_PAPER_SINGLE_Q_FAULT_STATE_SAT;
        }
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_SINGLE_Q_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_SINGLE_Q_RAMFUNC void fq_paper_single_q_update(fq_paper_single_q_state *s, const fq_paper_single_q_inputs *in, fq_paper_single_q_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_SINGLE_Q_FAULT_HALT) == 0u) {
        unsigned int clip = 0u;
        uint32_t j;
        fq_paper_single_q_q *z = s->z;            /* [xh; u] */
        /* correct: xh = xp + M r (a prediction-only step when r = 0) */
        fq_rows_q(z, FQ_PAPER_SINGLE_Q_NX, fq_paper_single_q_M, s->r, FQ_PAPER_SINGLE_Q_NY, fq_paper_single_q_ZX, s->xp, 1u, 1u, fq_paper_single_q_Z_SHIFT,
                  fq_paper_single_q_full_scale, 0u, &clip);
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        fq_rows_q(s->xp, FQ_PAPER_SINGLE_Q_NX, fq_paper_single_q_AB, z, FQ_PAPER_SINGLE_Q_NX + FQ_PAPER_SINGLE_Q_NU, NULL, NULL, 0u, 0u, fq_paper_single_q_AB_SHIFT,
                  fq_paper_single_q_full_scale, 0u, &clip);
        for (j = 0u; j < FQ_PAPER_SINGLE_Q_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_SINGLE_Q_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        fq_rows_q(s->yp, FQ_PAPER_SINGLE_Q_NY, fq_paper_single_q_YC, s->xp, FQ_PAPER_SINGLE_Q_NX, fq_paper_single_q_YD, s->u_prev, FQ_PAPER_SINGLE_Q_NU, 0u,
                  fq_paper_single_q_YP_SHIFT, fq_paper_single_q_full_scale, 0u, &clip);
        fq_rows_q(s->up, FQ_PAPER_SINGLE_Q_NU, fq_paper_single_q_NK, s->xp, FQ_PAPER_SINGLE_Q_NX, NULL, NULL, 0u, 0u, fq_paper_single_q_K_SHIFT,
                  fq_paper_single_q_full_scale, 0u, &clip);
        if (clip != 0u) {
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_SINGLE_Q_FAULT_STATE_SAT);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_SINGLE_Q_FAULT_STATE_SAT);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_SINGLE_Q_RAMFUNC void fq_paper_single_q_step(fq_paper_single_q_state *s, const fq_paper_single_q_inputs *in, fq_paper_single_q_outputs *out)
{
    fq_paper_single_q_output(s, in, out);
    fq_paper_single_q_update(s, in, out);
}
