/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 c93d3aeb2119c9022b75c2784d90d59a21b567b680a73ab882e2aa52c3535c77
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_20_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_20_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 1052 (12 in fq_paper_thermal_20_q_output: innovation 2p, command
 * m(p+1), volts m; 1040 in fq_paper_thermal_20_q_update: correction 2n(p+1), prediction 2n(2n+m), predicted
 * reading p(2n+m), predicted command m 2n). See controller.h for the algorithm, the API and the format.
 *
 * Coefficient tables are row-scaled: row j of a table multiplies inputs of fraction bits f_l
 * by integers q_jl = round(a_jl 2^(F_j - f_l)), so every product of the row carries F_j
 * fraction bits, the 64-bit sum is exact and cannot overflow (|q_jl| <= 2^62 / (n 2^31) for
 * n terms), and the row's _SHIFT entry (F_j minus the output's fraction bits) rounds it to
 * the output format (codegen/fixed_point.py).
 */
#include "fq_paper_thermal_20_q_controller.h"
#define FQ_INTEGER_ONLY
#include "fq_util.h"

const char fq_paper_thermal_20_q_design_sha256[65] = "c93d3aeb2119c9022b75c2784d90d59a21b567b680a73ab882e2aa52c3535c77";
const char fq_paper_thermal_20_q_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * RY: the unit coefficient of d = y - y_offset in each innovation row's scaling (a power of two);
 * r = RY d + RYP yp.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_RY[FQ_PAPER_THERMAL_20_Q_NY] = {
    1073741824, 1073741824
};

/*
 * RYP: minus the unit coefficient of the predicted reading yp in each innovation row's scaling.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_RYP[FQ_PAPER_THERMAL_20_Q_NY] = {
    -536870912, -536870912
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_R_SHIFT[FQ_PAPER_THERMAL_20_Q_NY] = {
    26u, 27u
};

/*
 * UP: the unit coefficient of the predicted command up in each command row's scaling (a power of two).
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_UP[FQ_PAPER_THERMAL_20_Q_NU] = {
    536870912, 536870912
};

/*
 * NKM: -K M (the LQR gain times the estimator gain, design.json active.lqr.K and
 * active.observer.M, product in double), m x p, row-scaled; u = sat(UP up + NKM r) = sat(-K xh).
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_NKM[FQ_PAPER_THERMAL_20_Q_NU * FQ_PAPER_THERMAL_20_Q_NY] = {
    /* row 0 */
    8154827, -29935513,
    /* row 1 */
    45208571, -135620814
};

/*
 * U_SHIFT: rounding shift of each command sum to the format of u.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_U_SHIFT[FQ_PAPER_THERMAL_20_Q_NU] = {
    25u, 24u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_ZX[FQ_PAPER_THERMAL_20_Q_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_M[FQ_PAPER_THERMAL_20_Q_NX * FQ_PAPER_THERMAL_20_Q_NY] = {
    /* row 0 */
    126790222, 202097268,
    /* row 1 */
    318500701, -539972288,
    /* row 2 */
    124885119, 53452757,
    /* row 3 */
    70366117, -10027100,
    /* row 4 */
    79112825, -38472340,
    /* row 5 */
    268611067, 26780317,
    /* row 6 */
    224805397, 97757029,
    /* row 7 */
    -310831923, 298273341,
    /* row 8 */
    -261900357, 172396753,
    /* row 9 */
    -330326961, 21418193,
    /* row 10 */
    612155723, -490249139,
    /* row 11 */
    -22599850, 241155545,
    /* row 12 */
    395607792, -182975260,
    /* row 13 */
    209593113, 396093811,
    /* row 14 */
    131758657, 397923472,
    /* row 15 */
    305504098, -133359154,
    /* row 16 */
    -81412539, -220091078,
    /* row 17 */
    -199273379, 336221405,
    /* row 18 */
    463593183, 444870608,
    /* row 19 */
    -418395322, 250659251,
    /* row 20 */
    -365363567, 449810484,
    /* row 21 */
    287780979, 50425878,
    /* row 22 */
    14762281, -655196624,
    /* row 23 */
    292374530, 526564635,
    /* row 24 */
    -97839897, 137887313,
    /* row 25 */
    -229217034, -629993574,
    /* row 26 */
    -21512786, -463878287,
    /* row 27 */
    -21723618, -416788163
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_Z_SHIFT[FQ_PAPER_THERMAL_20_Q_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 30u, 29u, 29u, 29u, 29u, 29u,
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u
};

/*
 * YC: C (design.json active.discrete_model.C), p x 2n, row-scaled for the predicted reading
 * yp = YC xp + YD u (computed by the update for the next output).
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_YC[FQ_PAPER_THERMAL_20_Q_NY * FQ_PAPER_THERMAL_20_Q_NX] = {
    /* row 0 */
    47188702, 17877329, 8303045, -5879281, 12704366, -4967870,
    -5660101, 4091636, 509920, 641207, -2784310, -1320716,
    -1139001, -3216246, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0,
    /* row 1 */
    46358667, -11303416, -23176004, 6515208, 9874999, -983917,
    2699958, 1087310, -2930877, 1562564, 983584, -3013947,
    -1363071, -3593065, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0
};

/*
 * YD: D (design.json active.discrete_model.D), p x m, in the predicted-reading rows' scaling.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_YD[FQ_PAPER_THERMAL_20_Q_NY * FQ_PAPER_THERMAL_20_Q_NU] = {
    /* row 0 */
    0, 0,
    /* row 1 */
    0, 0
};

/*
 * YP_SHIFT: rounding shift of each predicted-reading sum to the format of yp.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_YP_SHIFT[FQ_PAPER_THERMAL_20_Q_NY] = {
    27u, 27u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; up = NK xp.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_NK[FQ_PAPER_THERMAL_20_Q_NU * FQ_PAPER_THERMAL_20_Q_NX] = {
    /* row 0 */
    -39614548, 17265864, -3744482, 13357080, 5188135, 567689,
    -2081421, -2042942, 70141, 350821, 875558, -1278852,
    -4459665, 1525453, -39069552, 2760271, -1918163, -25828084,
    12481292, 15049412, 10099516, -3377336, -8279270, 6062546,
    -16351508, -8806046, -4970701, -14841765,
    /* row 1 */
    19557790, 5793342, 9196125, -265810, -9202111, 998240,
    -989533, 3982334, 1024532, 3952804, 3464402, 1697968,
    5104395, -1597233, -55003502, 76640670, 15397695, 19331453,
    -18100966, 11208899, -10872071, 9746362, 2383450, 12797818,
    7074406, 6288090, 5944790, -6247505
};

/*
 * K_SHIFT: rounding shift of each predicted-command sum to the format of up.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_K_SHIFT[FQ_PAPER_THERMAL_20_Q_NU] = {
    28u, 28u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_VQ[FQ_PAPER_THERMAL_20_Q_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_V_SHIFT[FQ_PAPER_THERMAL_20_Q_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_AB[FQ_PAPER_THERMAL_20_Q_NX * (FQ_PAPER_THERMAL_20_Q_NX + FQ_PAPER_THERMAL_20_Q_NU)] = {
    /* row 0 */
    67090505, -30844, -13898, 3624, -6604, 3905,
    -6478, 2485, 492, -3806, 254, 217,
    703, -2185, 3431239, -2547, -560, 839,
    -378, -757, -373, 96, 62, -694,
    160, 47, 144, -418, 4367, 2615,
    /* row 1 */
    459194, 66914079, -16467, 136659, -149641, 45435,
    2189, -21313, -43, -14104, -49393, -8283,
    525, -30568, 6065, 13709810, 1621, 11587,
    -6714, 3371, -3170, 464, -126, -3122,
    -2612, -944, 594, -4922, 9019, -32196,
    /* row 2 */
    51531, -7937, 66861852, -64820, -75429, -2681,
    7932, 6459, -1799, -3174, 6645, -1301,
    -11308, -6202, 708, 549, 6848949, -4438,
    -2882, -176, 468, 706, 1370, -606,
    534, -17, -1565, -953, 1498, -3549,
    /* row 3 */
    -47594, -166437, 255296, 66197314, -14245, 1454,
    83866, 137808, -13105, 24097, -3974, 9111,
    -10972, 13361, 1549, -9120, 8694, 13653296,
    -2471, -2, 5932, 10323, -2222, 4534,
    2272, -130, -1386, 2272, 39137, -25085,
    /* row 4 */
    48707, 176477, 317823, -8366, 66037016, -3358,
    65771, 32132, -12586, -74102, 21747, 5975,
    6177, -22807, -383, 8860, 9636, -4537,
    6823011, -112, 4714, 1861, -2026, -12508,
    -132, -1283, -779, -4167, -39997, 48797,
    /* row 5 */
    176771, -126962, 42564, -22109, -16878, 65802967,
    -123410, 169109, 11732, -10732, -24288, -326,
    -10862, -921, -13291, -7600, 1515, -1919,
    -339, 13624306, -8329, 12022, 1463, -294,
    -1472, -731, -1786, 542, -127254, -73953,
    /* row 6 */
    399861, 31931, 12033, -373978, -263488, 113977,
    64871449, 26990, 8641, -6338, -308116, -87688,
    60365, -23746, 7930, -11007, -180, -24828,
    -8586, 7920, 13560795, 1462, 1989, 1755,
    -21213, -13257, 8653, -3147, -41347, 78086,
    /* row 7 */
    -133619, 21841, -3243, -586650, -89966, -182732,
    17727, 64428389, -9691, 10244, 57166, -68661,
    223043, 21530, -3450, 9114, 1989, -36618,
    -3759, -12075, 827, 13529051, -962, 1352,
    4701, -11159, 31801, 1849, 18477, -82004,
    /* row 8 */
    -168327, 10124, -67179, 138120, 126149, -29354,
    93228, -303, 63986936, -9102, -50889, 186064,
    67171, 13481, -3035, -263, 23306, 6061,
    3119, -2301, 7997, 715, 27006700, -2625,
    -3826, 27442, 8550, 1619, 24173, -23344,
    /* row 9 */
    1204005, 313091, 113995, -529177, 1507503, -44254,
    22665, 41091, 232, 63810746, 251818, 81102,
    50028, -412053, 15116, 11984, 1178, -26478,
    42308, -693, 6779, 2713, -1342, 26988318,
    18958, 12284, 9979, -66552, -117989, -194397,
    /* row 10 */
    -238803, 131985, -90309, 44483, -32882, -7543,
    327220, -46238, -303, -76063, 62722409, 2554,
    -29483, 3556, -1835, 12086, -2475, 13111,
    -4336, -326, 22417, -2407, -206, -9634,
    13413436, -1265, -4714, 2912, 112776, -87057,
    /* row 11 */
    -85289, 98613, 26505, -5960, -52060, -19027,
    369009, 291098, -171070, -85504, -70179, 61771071,
    3973, 18129, -919, 8276, 3437, -11290,
    -10078, -2660, 22981, 16610, -21719, -10652,
    -8055, 26698369, 3669, 5446, 41138, -70740,
    /* row 12 */
    -228491, -30332, 662314, 37327, -62341, -29162,
    -255424, -966459, -48528, -94368, -21684, -44707,
    61467009, 14737, -2432, 2009, 22516, 3493,
    -8543, -2585, -16862, -64275, -7371, -9921,
    -2790, -3048, 26650855, 1959, 73233, -137493,
    /* row 13 */
    284137, 480065, 353281, -195725, 244611, -10081,
    52394, -41518, -10519, 499658, -22814, -2076,
    -48517, 59569428, 1196, 27396, 10584, -10061,
    4373, 621, 3860, -5066, -1689, 59374,
    3211, 2629, -6787, 26403937, 68443, 53767,
    /* row 14 */
    -719599, -1204103, -542397, 140728, -256857, 153026,
    -251583, 96519, 19041, -147115, 9440, 8365,
    26915, -82867, 66917867, -140501, -31105, 37548,
    -19120, -24311, -23160, 7047, 3734, -37152,
    6578, 2407, 7445, -21996, 170726, 102180,
    /* row 15 */
    4478685, -1902925, -161531, 1330416, -1456066, 441760,
    22358, -207218, -314, -135952, -477361, -79813,
    4602, -291496, 97425, 66711292, 13046, 158464,
    -90359, 47958, -30135, -2563, -1255, -39733,
    -41797, -14672, 6112, -67991, 88122, -314389,
    /* row 16 */
    1004836, -155190, -4820749, -1261580, -1467466, -52120,
    153674, 124747, -35885, -61192, 127813, -25284,
    -217252, -118350, 22407, 5404, 66577786, -129649,
    -81274, -5214, 14377, 18039, 24240, -16005,
    14789, -2053, -45407, -26705, 29277, -69276,
    /* row 17 */
    -463428, -1619536, 2483883, -8879776, -136985, 13530,
    812146, 1332562, -126451, 232509, -41005, 87974,
    -104545, 126996, 11098, -144362, 127220, 65921744,
    -26404, 454, 85635, 146233, -30302, 60120,
    20703, 4787, -20688, 30857, 381052, -244477,
    /* row 18 */
    948033, 3432623, 6181958, -160380, -20875943, -64612,
    1272724, 621319, -242796, -1429588, 419884, 116483,
    120917, -432186, 709, 290387, 293665, -93785,
    65797459, -4405, 135429, 57590, -56083, -341736,
    11886, -16930, -6833, -110881, -778330, 950642,
    /* row 19 */
    1716618, -1234045, 413466, -216290, -163099, -12703219,
    -1193685, 1633585, 113232, -103721, -232522, -2652,
    -103143, -9078, -114448, -116279, 21852, -26092,
    -6098, 65508315, -122066, 173119, 22028, -10014,
    -22339, -7294, -24483, 4634, -1237692, -719718,
    /* row 20 */
    3881078, 308518, 113929, -3621655, -2549410, 1102201,
    -21716780, 257691, 83447, -61466, -2956213, -838657,
    577503, -226096, 110411, -96086, 232, -366091,
    -127324, 114931, 64580579, 23121, 25068, 12761,
    -308185, -186694, 123969, -46253, -402546, 758051,
    /* row 21 */
    -1295093, 213860, -32329, -5673501, -869363, -1765450,
    168697, -25989564, -93113, 98067, 546999, -655735,
    2129882, 205389, -44606, 95684, 18703, -551421,
    -51499, -178199, 13884, 64124835, -15786, 19914,
    64518, -153639, 456142, 32210, 179724, -795162,
    /* row 22 */
    -814582, 49278, -325104, 666668, 608205, -141541,
    449128, -1520, -15114922, -43653, -244016, 887676,
    320762, 64166, -21758, 431, 107101, 52466,
    25641, -16054, 54303, 3398, 63728558, -15734,
    -27012, 194645, 63730, 12318, 117143, -113063,
    /* row 23 */
    5826510, 1515909, 553341, -2555226, 7275794, -213716,
    109233, 196892, 1076, -15966148, 1204133, 386623,
    238048, -1951269, 123795, 110657, 15308, -217017,
    331246, -10809, 36565, 19988, -6410, 63580409,
    133592, 86333, 64839, -458230, -571707, -940661,
    /* row 24 */
    -2301587, 1271979, -871441, 425134, -319885, -71217,
    3140075, -442484, -2719, -727708, -42335312, 24570,
    -279783, 31936, -37829, 161032, -39113, 141343,
    -47391, -5643, 326197, -38727, -2177, -143949,
    62436925, -10471, -65111, 30347, 1088449, -839279,
    /* row 25 */
    -409180, 474134, 126612, -30641, -251070, -90994,
    1765806, 1392141, -817118, -407837, -333666, -25694990,
    18579, 84534, -8020, 56486, 18722, -55345,
    -52875, -15999, 172745, 128949, -162083, -79998,
    -50501, 61499346, 18957, 32179, 197987, -340215,
    /* row 26 */
    -1099175, -147030, 3182779, 186964, -297580, -137831,
    -1222066, -4616830, -231220, -450359, -102313, -212166,
    -27137096, 69737, -21357, 4455, 164285, 23272,
    -46296, -17304, -124174, -471890, -51755, -79512,
    -17031, -29639, 61168997, 14375, 352342, -660392,
    /* row 27 */
    1370101, 2299221, 1690215, -937360, 1175994, -48081,
    249655, -196012, -49878, 2372532, -109494, -10346,
    -228609, -36089402, 17856, 212896, 80722, -81453,
    41792, 1268, 27378, -31225, -11639, 453423,
    11445, 11837, -48794, 59347897, 326767, 256386
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_AB_SHIFT[FQ_PAPER_THERMAL_20_Q_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 25u, 26u, 26u, 26u, 26u, 26u,
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_y_offset[FQ_PAPER_THERMAL_20_Q_NY] = {
    -20309647, -9669901
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range) in
 * the reading's format (nearest code, at most 2^31: then every code is in range); |y| beyond
 * it is invalid. Each reading's format reaches at least 2 x its range
 * (manifest.json fixed_point.input_full_scale): a reading beyond the range is caught here
 * before it saturates.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int64_t fq_paper_thermal_20_q_y_range[FQ_PAPER_THERMAL_20_Q_NY] = {
    INT64_C(687194767), INT64_C(687194767)
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_u_max[FQ_PAPER_THERMAL_20_Q_NU] = {
    1073741824, 1073741824
};

/* the limit of a state or reading row: full scale (fq_rows_q clamps every row to a limit) */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_full_scale[1] = { INT32_MAX };

FQ_PAPER_THERMAL_20_Q_CODE_SECTION void fq_paper_thermal_20_q_init(fq_paper_thermal_20_q_state *s)
{
    fq_paper_thermal_20_q_reset(s);
}

/* zero estimate and held command, so yp = 0 and up = 0 (the faults and counters are kept) */
static void fq_paper_thermal_20_q_zero_estimate(fq_paper_thermal_20_q_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_THERMAL_20_Q_NX + FQ_PAPER_THERMAL_20_Q_NU); j++) {
        s->z[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_NU; j++) {
        s->u_prev[j] = 0;
        s->up[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_NY; j++) {
        s->yp[j] = 0;
        s->r[j] = 0;
    }
}

FQ_PAPER_THERMAL_20_Q_CODE_SECTION void fq_paper_thermal_20_q_reset(fq_paper_thermal_20_q_state *s)
{
    uint32_t i;
    fq_paper_thermal_20_q_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings (in.valid and the range): .invalid, the run counters, sensor fault bits */
static unsigned int fq_paper_thermal_20_q_check_inputs(fq_paper_thermal_20_q_state *s, const fq_paper_thermal_20_q_inputs *in, fq_paper_thermal_20_q_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NY; i++) {
        const int64_t y = (int64_t)in->y[i];
        const unsigned int flagged = ((unsigned int)in->valid >> i) & 1u;
        if ((flagged == 0u) || (y > fq_paper_thermal_20_q_y_range[i]) || (y < -fq_paper_thermal_20_q_y_range[i])) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_THERMAL_20_Q_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_THERMAL_20_Q_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_THERMAL_20_Q_RAMFUNC void fq_paper_thermal_20_q_output(fq_paper_thermal_20_q_state *s, const fq_paper_thermal_20_q_inputs *in, fq_paper_thermal_20_q_outputs *out)
{
    unsigned int w = fq_paper_thermal_20_q_check_inputs(s, in, out);
    unsigned int clip = 0u;
    uint32_t i;
    fq_paper_thermal_20_q_q *r = s->r;                /* innovation (zero when the sample is dropped) */
    fq_paper_thermal_20_q_q *z = s->z;                /* [xh; u]: the command here, the corrected estimate in the update */

    for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NY; i++) {
        r[i] = 0;
    }
    if ((w == 0u) && (out->invalid == 0u)) {
        /* r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update (RYP = -1 scaled) */
        for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NY; i++) {
            const fq_paper_thermal_20_q_q d = fq_satf_q((int64_t)in->y[i] - (int64_t)fq_paper_thermal_20_q_y_offset[i], INT32_MAX, &clip);
            const int64_t acc = ((int64_t)fq_paper_thermal_20_q_RY[i] * (int64_t)d) + ((int64_t)fq_paper_thermal_20_q_RYP[i] * (int64_t)s->yp[i]);
            r[i] = fq_satf_q(fq_rshift_q(acc, fq_paper_thermal_20_q_R_SHIFT[i]), INT32_MAX, &clip);
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (NKM = -K M; r = 0: u = sat(up)) */
    {
        unsigned int at_limit = 0u;
        fq_rows_q(&z[FQ_PAPER_THERMAL_20_Q_NX], FQ_PAPER_THERMAL_20_Q_NU, fq_paper_thermal_20_q_NKM, r, FQ_PAPER_THERMAL_20_Q_NY, fq_paper_thermal_20_q_UP, s->up, 1u, 1u,
                  fq_paper_thermal_20_q_U_SHIFT, fq_paper_thermal_20_q_u_max, 1u, &at_limit);
        if (at_limit != 0u) {
            w |= FQ_PAPER_THERMAL_20_Q_STATUS_CMD_SAT;
        }
    }
    if ((w & FQ_PAPER_THERMAL_20_Q_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_thermal_20_q_zero_estimate(s);
        for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NU; i++) {
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        for (i = 0u; i < FQ_PAPER_THERMAL_20_Q_NU; i++) {
            const fq_paper_thermal_20_q_q u = z[FQ_PAPER_THERMAL_20_Q_NX + i];
            out->u[i] = u;
            out->volts[i] = fq_satf_q(fq_rshift_q((int64_t)fq_paper_thermal_20_q_VQ[i] * (int64_t)u, fq_paper_thermal_20_q_V_SHIFT[i]),
                                      INT32_MAX, &clip);
        }
        if (clip != 0u) {
            w |= FQ_PAPER_THERMAL_20_Q_FAULT_STATE_SAT;
        }
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_20_Q_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_THERMAL_20_Q_RAMFUNC void fq_paper_thermal_20_q_update(fq_paper_thermal_20_q_state *s, const fq_paper_thermal_20_q_inputs *in, fq_paper_thermal_20_q_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_THERMAL_20_Q_FAULT_HALT) == 0u) {
        unsigned int clip = 0u;
        uint32_t j;
        fq_paper_thermal_20_q_q *z = s->z;            /* [xh; u] */
        /* correct: xh = xp + M r (a prediction-only step when r = 0) */
        fq_rows_q(z, FQ_PAPER_THERMAL_20_Q_NX, fq_paper_thermal_20_q_M, s->r, FQ_PAPER_THERMAL_20_Q_NY, fq_paper_thermal_20_q_ZX, s->xp, 1u, 1u, fq_paper_thermal_20_q_Z_SHIFT,
                  fq_paper_thermal_20_q_full_scale, 0u, &clip);
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        fq_rows_q(s->xp, FQ_PAPER_THERMAL_20_Q_NX, fq_paper_thermal_20_q_AB, z, FQ_PAPER_THERMAL_20_Q_NX + FQ_PAPER_THERMAL_20_Q_NU, NULL, NULL, 0u, 0u, fq_paper_thermal_20_q_AB_SHIFT,
                  fq_paper_thermal_20_q_full_scale, 0u, &clip);
        for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_THERMAL_20_Q_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        fq_rows_q(s->yp, FQ_PAPER_THERMAL_20_Q_NY, fq_paper_thermal_20_q_YC, s->xp, FQ_PAPER_THERMAL_20_Q_NX, fq_paper_thermal_20_q_YD, s->u_prev, FQ_PAPER_THERMAL_20_Q_NU, 0u,
                  fq_paper_thermal_20_q_YP_SHIFT, fq_paper_thermal_20_q_full_scale, 0u, &clip);
        fq_rows_q(s->up, FQ_PAPER_THERMAL_20_Q_NU, fq_paper_thermal_20_q_NK, s->xp, FQ_PAPER_THERMAL_20_Q_NX, NULL, NULL, 0u, 0u, fq_paper_thermal_20_q_K_SHIFT,
                  fq_paper_thermal_20_q_full_scale, 0u, &clip);
        if (clip != 0u) {
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_THERMAL_20_Q_FAULT_STATE_SAT);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_THERMAL_20_Q_FAULT_STATE_SAT);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_THERMAL_20_Q_RAMFUNC void fq_paper_thermal_20_q_step(fq_paper_thermal_20_q_state *s, const fq_paper_thermal_20_q_inputs *in, fq_paper_thermal_20_q_outputs *out)
{
    fq_paper_thermal_20_q_output(s, in, out);
    fq_paper_thermal_20_q_update(s, in, out);
}
