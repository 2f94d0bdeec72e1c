/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 4a4d7c630f77f5c99b79f329f3f62077b23d9df59f34a199167c6f7d41b21793
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 1052 (12 in fq_paper_thermal_30_q_output: innovation 2p, command
 * m(p+1), volts m; 1040 in fq_paper_thermal_30_q_update: correction 2n(p+1), prediction 2n(2n+m), predicted
 * reading p(2n+m), predicted command m 2n). See controller.h for the algorithm, the API and the format.
 *
 * Coefficient tables are row-scaled: row j of a table multiplies inputs of fraction bits f_l
 * by integers q_jl = round(a_jl 2^(F_j - f_l)), so every product of the row carries F_j
 * fraction bits, the 64-bit sum is exact and cannot overflow (|q_jl| <= 2^62 / (n 2^31) for
 * n terms), and the row's _SHIFT entry (F_j minus the output's fraction bits) rounds it to
 * the output format (codegen/fixed_point.py).
 */
#include "fq_paper_thermal_30_q_controller.h"
#define FQ_INTEGER_ONLY
#include "fq_util.h"

const char fq_paper_thermal_30_q_design_sha256[65] = "4a4d7c630f77f5c99b79f329f3f62077b23d9df59f34a199167c6f7d41b21793";
const char fq_paper_thermal_30_q_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * RY: the unit coefficient of d = y - y_offset in each innovation row's scaling (a power of two);
 * r = RY d + RYP yp.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_RY[FQ_PAPER_THERMAL_30_Q_NY] = {
    1073741824, 1073741824
};

/*
 * RYP: minus the unit coefficient of the predicted reading yp in each innovation row's scaling.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_RYP[FQ_PAPER_THERMAL_30_Q_NY] = {
    -536870912, -536870912
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_R_SHIFT[FQ_PAPER_THERMAL_30_Q_NY] = {
    26u, 27u
};

/*
 * UP: the unit coefficient of the predicted command up in each command row's scaling (a power of two).
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_UP[FQ_PAPER_THERMAL_30_Q_NU] = {
    536870912, 536870912
};

/*
 * NKM: -K M (the LQR gain times the estimator gain, design.json active.lqr.K and
 * active.observer.M, product in double), m x p, row-scaled; u = sat(UP up + NKM r) = sat(-K xh).
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_NKM[FQ_PAPER_THERMAL_30_Q_NU * FQ_PAPER_THERMAL_30_Q_NY] = {
    /* row 0 */
    -4080066, -10813974,
    /* row 1 */
    35861940, -101716959
};

/*
 * U_SHIFT: rounding shift of each command sum to the format of u.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_U_SHIFT[FQ_PAPER_THERMAL_30_Q_NU] = {
    26u, 24u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_ZX[FQ_PAPER_THERMAL_30_Q_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_M[FQ_PAPER_THERMAL_30_Q_NX * FQ_PAPER_THERMAL_30_Q_NY] = {
    /* row 0 */
    137968051, 206275305,
    /* row 1 */
    153834930, -283008243,
    /* row 2 */
    154112853, 67396239,
    /* row 3 */
    46295010, -9298594,
    /* row 4 */
    72534898, -39259569,
    /* row 5 */
    155308551, 2160876,
    /* row 6 */
    118996224, 49134473,
    /* row 7 */
    -327070909, 306485643,
    /* row 8 */
    -134564030, 82876492,
    /* row 9 */
    -183059611, 6882483,
    /* row 10 */
    306030221, -250757729,
    /* row 11 */
    -18718813, 277992522,
    /* row 12 */
    397987552, -200673054,
    /* row 13 */
    100840630, 202384141,
    /* row 14 */
    144285742, 407060618,
    /* row 15 */
    319884342, -148830939,
    /* row 16 */
    -77941701, -196867372,
    /* row 17 */
    -194775168, 343321211,
    /* row 18 */
    232265822, 221843773,
    /* row 19 */
    -199696122, 131576962,
    /* row 20 */
    -183000676, 216549643,
    /* row 21 */
    133929703, 21243373,
    /* row 22 */
    839420, -318863697,
    /* row 23 */
    144598359, 259589199,
    /* row 24 */
    -71034966, 155291086,
    /* row 25 */
    -112646586, -315343330,
    /* row 26 */
    5188286, -458446802,
    /* row 27 */
    -14215005, -222049084
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_Z_SHIFT[FQ_PAPER_THERMAL_30_Q_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 28u, 29u, 28u, 29u, 29u, 29u, 29u, 29u, 29u, 29u,
    29u, 29u, 29u, 28u, 29u, 28u, 29u, 29u, 29u, 29u, 29u, 29u
};

/*
 * YC: C (design.json active.discrete_model.C), p x 2n, row-scaled for the predicted reading
 * yp = YC xp + YD u (computed by the update for the next output).
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_YC[FQ_PAPER_THERMAL_30_Q_NY * FQ_PAPER_THERMAL_30_Q_NX] = {
    /* row 0 */
    47188702, 35754657, 8303045, -11758561, 12704366, -9935740,
    -11320202, 4091636, 1019840, 1282414, -5568621, -1320716,
    -1139001, -6432492, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0,
    /* row 1 */
    46358667, -22606832, -23176004, 13030416, 9874999, -1967833,
    5399915, 1087310, -5861754, 3125129, 1967169, -3013947,
    -1363071, -7186131, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0
};

/*
 * YD: D (design.json active.discrete_model.D), p x m, in the predicted-reading rows' scaling.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_YD[FQ_PAPER_THERMAL_30_Q_NY * FQ_PAPER_THERMAL_30_Q_NU] = {
    /* row 0 */
    0, 0,
    /* row 1 */
    0, 0
};

/*
 * YP_SHIFT: rounding shift of each predicted-reading sum to the format of yp.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_YP_SHIFT[FQ_PAPER_THERMAL_30_Q_NY] = {
    27u, 27u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; up = NK xp.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_NK[FQ_PAPER_THERMAL_30_Q_NU * FQ_PAPER_THERMAL_30_Q_NX] = {
    /* row 0 */
    -44126897, 31569564, -3238458, 19171568, 5014587, -1198166,
    -3479614, -1310227, 662739, -479265, 2966767, 233950,
    -2534429, 5307166, -20826259, -15795005, -752621, -31320407,
    30156854, 29750179, 18936738, -7677463, -12955259, 7088523,
    -16375849, -17094390, -5942250, -26991843,
    /* row 1 */
    9846475, 10885705, 3005324, 1894766, -5038503, 1607336,
    -1036434, 1299047, 553824, 2462267, 2467227, 244673,
    1596286, -481604, -41014414, 59801994, 8360414, 15513368,
    -24290141, 14142908, -11757937, 10502020, 1980705, 15381744,
    4395383, 6772240, 3691991, -6611269
};

/*
 * K_SHIFT: rounding shift of each predicted-command sum to the format of up.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_K_SHIFT[FQ_PAPER_THERMAL_30_Q_NU] = {
    28u, 28u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_VQ[FQ_PAPER_THERMAL_30_Q_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_V_SHIFT[FQ_PAPER_THERMAL_30_Q_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_AB[FQ_PAPER_THERMAL_30_Q_NX * (FQ_PAPER_THERMAL_30_Q_NX + FQ_PAPER_THERMAL_30_Q_NU)] = {
    /* row 0 */
    67090559, -71821, -15400, 10888, -10529, 12740,
    -6599, 2334, 407, -8613, -170, 231,
    760, -6148, 3431240, -2893, -611, 964,
    -1024, -589, -763, 86, 101, -1526,
    131, 98, 151, -1081, 4963, 2953,
    /* row 1 */
    189150, 66917700, -15367, 149027, -86750, 58781,
    2283, -14296, -258, -18773, -25122, -4410,
    1160, -36851, 2342, 6855029, 567, 6216,
    -7529, 2141, -3007, -17, -191, -3761,
    -1335, -1018, 420, -5787, 6329, -15453,
    /* row 2 */
    45538, -23001, 66903540, -139751, -81485, -6122,
    11915, 9915, -2516, -8932, 7834, -366,
    -12459, -14664, 606, 306, 6850371, -4782,
    -6176, -202, 1480, 943, 2543, -1566,
    616, 223, -1723, -2217, 1665, -3536,
    /* row 3 */
    -9218, -154123, 117627, 66241352, -5290, -76,
    43323, 74819, -8738, 27813, -1953, 6338,
    -8542, 19190, 1023, -4139, 4004, 6828153,
    -2346, -53, 6121, 5566, -2820, 5043,
    1138, 359, -1113, 3074, 19405, -12990,
    /* row 4 */
    -14162, 305341, 293774, -9455, 66072913, 767,
    71477, 35924, -16911, -162380, 29670, 9122,
    6706, -68560, -1456, 7233, 8813, -4288,
    13648477, 144, 10208, 2120, -5236, -26955,
    411, -1701, -707, -11495, -38834, 50359,
    /* row 5 */
    167370, -73698, 18247, -28158, -964, 65857594,
    -70079, 88204, 7428, -12763, -18423, -596,
    -8432, -1145, -5298, -1979, 654, -1167,
    172, 6814021, -9475, 6260, 1891, -572,
    -1167, -850, -1305, 511, -66112, -37182,
    /* row 6 */
    392515, 83018, 75742, -726269, -240921, 194612,
    64941547, 33820, 16705, -16083, -327583, -97370,
    66562, -68291, 7804, -10354, 1998, -24082,
    -15623, 6778, 27131195, 1931, 6190, 3045,
    -22546, -29173, 9503, -9161, -42592, 78685,
    /* row 7 */
    -143632, -14637, 52084, -1079700, -74894, -351139,
    24612, 64500567, -4522, 23491, 77830, -77390,
    236736, 39262, -3620, 7121, 3881, -33406,
    -6485, -11583, 2597, 13534001, -504, 3118,
    6121, -24717, 33679, 3174, 19668, -81769,
    /* row 8 */
    -190133, 5020, -113371, 136531, 57069, -33803,
    125439, 20394, 64095792, -29782, -95690, 224592,
    73456, 31889, -3409, -785, 21733, 1274,
    1504, -1447, 20412, 2134, 54043288, -6841,
    -6903, 65479, 9412, 3916, 24964, -23190,
    /* row 9 */
    537919, 238273, 15630, -470156, 697633, -52387,
    7990, 23591, -2789, 63876579, 137359, 47228,
    28372, -492931, 6462, 3432, -827, -11214,
    38453, -625, 6319, 1565, -2139, 26997363,
    10264, 14120, 5452, -77703, -57071, -95055,
    /* row 10 */
    -266055, 257541, -71199, 89391, -1130, -40283,
    308052, -25594, -11477, -140804, 62828560, -2427,
    -37970, 15147, -2301, 11865, -1822, 13128,
    -6497, -1189, 42193, -989, -3485, -17708,
    13420741, -3901, -5883, 6933, 111774, -88936,
    /* row 11 */
    -81697, 180199, 86749, 102683, -1391, -45035,
    330578, 256407, -132704, -144431, -90065, 61868527,
    12771, 50966, -857, 7691, 5503, -7363,
    -16684, -2900, 40671, 14221, -32871, -17642,
    -9425, 53423618, 4883, 12926, 40909, -71921,
    /* row 12 */
    -213741, -2699, 588812, -121548, -53944, -106439,
    -230962, -912624, -42352, -175394, -55657, -35930,
    61576456, 63325, -2179, 3994, 19993, -3238,
    -16511, -4236, -30352, -60558, -13037, -18002,
    -5130, -3670, 26665957, 8596, 71720, -139016,
    /* row 13 */
    27480, 379062, 140354, -102101, 30198, -10997,
    5408, -24598, -4044, 419055, -3374, 2643,
    -15824, 59603135, -1369, 10230, 4046, -1813,
    -1960, 279, 996, -2797, -1353, 48247,
    2160, 3647, -2226, 26408609, 35982, 27807,
    /* row 14 */
    -717261, -2803865, -601078, 423110, -409515, 497716,
    -256344, 90768, 15766, -332913, -6943, 8910,
    29091, -233574, 66917917, -160741, -34107, 44817,
    -53914, -14468, -47273, 6443, 6112, -82287,
    4884, 5041, 7901, -58199, 193929, 115355,
    /* row 15 */
    3690419, -3734998, -300691, 2902005, -1688385, 1143362,
    45318, -277713, -4892, -362143, -485850, -85013,
    21767, -702916, 77214, 66714916, 5924, 170813,
    -204541, 61286, -55527, -9828, -4406, -98101,
    -42645, -31489, 9696, -161077, 123599, -301863,
    /* row 16 */
    888147, -449304, -4007902, -2720798, -1585647, -119081,
    230967, 191733, -49702, -172344, 150714, -7387,
    -239403, -279851, 19414, -1712, 66619414, -139744,
    -174642, -5974, 44659, 24942, 42768, -42327,
    17162, 3359, -50001, -62435, 32549, -69018,
    /* row 17 */
    -179268, -2999960, 2289733, -16903657, -101337, -2827,
    839353, 1447596, -168723, 537044, -40192, 122154,
    -163126, 365154, 18383, -132060, 117210, 65965725,
    -49163, -1075, 176818, 158044, -78069, 135083,
    20779, 23807, -32889, 85002, 377894, -253222,
    /* row 18 */
    -138289, 2969896, 2857935, -90120, -10089310, 8000,
    691912, 347442, -163207, -1567054, 286158, 88333,
    65556, -650887, -15346, 121411, 134818, -43272,
    65833324, 1535, 146827, 32579, -73360, -370044,
    13848, -4377, -2363, -156712, -377886, 490571,
    /* row 19 */
    3254042, -1433141, 354554, -549293, -18257, -24346942,
    -1356121, 1704730, 143445, -246717, -353222, -10935,
    -160671, -22394, -75042, -63063, 18831, -32133,
    2736, 65562854, -277594, 180412, 56533, -28157,
    -34877, -18050, -36469, 8369, -1286228, -723824,
    /* row 20 */
    1905784, 401596, 366081, -3518203, -1166070, 941314,
    -10520100, 161685, 80626, -77985, -1572261, -465860,
    318607, -325158, 54296, -43280, 16025, -177635,
    -116048, 49143, 64650574, 14971, 41181, 9368,
    -163813, -206036, 68172, -67033, -207363, 382030,
    /* row 21 */
    -1393891, -137864, 504134, -10446595, -724130, -3393983,
    235455, -25294546, -43439, 224857, 745290, -739529,
    2261828, 374815, -47107, 66588, 46337, -504665,
    -87965, -171045, 41527, 64196906, -10916, 45841,
    85158, -342170, 483486, 56828, 191381, -793108,
    /* row 22 */
    -460185, 12396, -274349, 329196, 137365, -81545,
    302131, 48986, -7295940, -71410, -229513, 536081,
    175550, 75969, -12244, -1690, 47821, 8782,
    8389, -4920, 70386, 6863, 63837274, -21514,
    -24693, 233130, 35005, 14781, 60471, -56174,
    /* row 23 */
    2603159, 1153663, 76510, -2271209, 3368549, -253033,
    38731, 113204, -13446, -15650127, 657166, 225251,
    135096, -2335783, 53900, 36650, -2675, -93765,
    303209, -7433, 33241, 11516, -12216, 63646197,
    72512, 99665, 35778, -539023, -276562, -460111,
    /* row 24 */
    -2565402, 2483649, -686662, 854620, -13870, -385389,
    2957583, -244610, -109697, -1347693, -41322086, -22990,
    -360613, 139947, -44622, 157849, -29584, 141611,
    -63100, -18219, 614117, -18112, -48990, -265289,
    62542921, -40863, -82064, 76757, 1079066, -857648,
    /* row 25 */
    -196014, 433329, 208788, 245139, -3660, -107839,
    791303, 613394, -317105, -344578, -214198, -12616113,
    30170, 119245, -3785, 26119, 16893, -13387,
    -40251, -8873, 153558, 55811, -123763, -66729,
    -30218, 61596668, 13873, 39527, 98467, -173001,
    /* row 26 */
    -1028019, -14035, 2829755, -569855, -257632, -506732,
    -1105797, -4362005, -201964, -837356, -264229, -170589,
    -26618284, 299331, -19514, 18930, 145941, -25710,
    -88431, -29315, -223923, -445013, -91181, -145697,
    -34000, -41726, 61278277, 62549, 345107, -667875,
    /* row 27 */
    134984, 1815047, 671278, -489345, 147490, -52514,
    25875, -116378, -19199, 1990728, -16722, 12227,
    -74616, -35931142, -5371, 81248, 31306, -17357,
    -4196, 405, 6616, -17530, -9212, 372924,
    9738, 19197, -15976, 59381593, 171987, 132642
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_AB_SHIFT[FQ_PAPER_THERMAL_30_Q_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 27u, 26u, 27u, 26u, 26u, 26u, 26u, 26u, 26u, 26u,
    26u, 26u, 26u, 27u, 26u, 27u, 26u, 26u, 26u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_y_offset[FQ_PAPER_THERMAL_30_Q_NY] = {
    -34861831, -14645198
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range) in
 * the reading's format (nearest code, at most 2^31: then every code is in range); |y| beyond
 * it is invalid. Each reading's format reaches at least 2 x its range
 * (manifest.json fixed_point.input_full_scale): a reading beyond the range is caught here
 * before it saturates.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int64_t fq_paper_thermal_30_q_y_range[FQ_PAPER_THERMAL_30_Q_NY] = {
    INT64_C(687194767), INT64_C(687194767)
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_u_max[FQ_PAPER_THERMAL_30_Q_NU] = {
    1073741824, 1073741824
};

/* the limit of a state or reading row: full scale (fq_rows_q clamps every row to a limit) */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_full_scale[1] = { INT32_MAX };

FQ_PAPER_THERMAL_30_Q_CODE_SECTION void fq_paper_thermal_30_q_init(fq_paper_thermal_30_q_state *s)
{
    fq_paper_thermal_30_q_reset(s);
}

/* zero estimate and held command, so yp = 0 and up = 0 (the faults and counters are kept) */
static void fq_paper_thermal_30_q_zero_estimate(fq_paper_thermal_30_q_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_THERMAL_30_Q_NX + FQ_PAPER_THERMAL_30_Q_NU); j++) {
        s->z[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NU; j++) {
        s->u_prev[j] = 0;
        s->up[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NY; j++) {
        s->yp[j] = 0;
        s->r[j] = 0;
    }
}

FQ_PAPER_THERMAL_30_Q_CODE_SECTION void fq_paper_thermal_30_q_reset(fq_paper_thermal_30_q_state *s)
{
    uint32_t i;
    fq_paper_thermal_30_q_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings (in.valid and the range): .invalid, the run counters, sensor fault bits */
static unsigned int fq_paper_thermal_30_q_check_inputs(fq_paper_thermal_30_q_state *s, const fq_paper_thermal_30_q_inputs *in, fq_paper_thermal_30_q_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NY; i++) {
        const int64_t y = (int64_t)in->y[i];
        const unsigned int flagged = ((unsigned int)in->valid >> i) & 1u;
        if ((flagged == 0u) || (y > fq_paper_thermal_30_q_y_range[i]) || (y < -fq_paper_thermal_30_q_y_range[i])) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_THERMAL_30_Q_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_THERMAL_30_Q_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_THERMAL_30_Q_RAMFUNC void fq_paper_thermal_30_q_output(fq_paper_thermal_30_q_state *s, const fq_paper_thermal_30_q_inputs *in, fq_paper_thermal_30_q_outputs *out)
{
    unsigned int w = fq_paper_thermal_30_q_check_inputs(s, in, out);
    unsigned int clip = 0u;
    uint32_t i;
    fq_paper_thermal_30_q_q *r = s->r;                /* innovation (zero when the sample is dropped) */
    fq_paper_thermal_30_q_q *z = s->z;                /* [xh; u]: the command here, the corrected estimate in the update */

    for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NY; i++) {
        r[i] = 0;
    }
    if ((w == 0u) && (out->invalid == 0u)) {
        /* r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update (RYP = -1 scaled) */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NY; i++) {
            const fq_paper_thermal_30_q_q d = fq_satf_q((int64_t)in->y[i] - (int64_t)fq_paper_thermal_30_q_y_offset[i], INT32_MAX, &clip);
            const int64_t acc = ((int64_t)fq_paper_thermal_30_q_RY[i] * (int64_t)d) + ((int64_t)fq_paper_thermal_30_q_RYP[i] * (int64_t)s->yp[i]);
            r[i] = fq_satf_q(fq_rshift_q(acc, fq_paper_thermal_30_q_R_SHIFT[i]), INT32_MAX, &clip);
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (NKM = -K M; r = 0: u = sat(up)) */
    {
        unsigned int at_limit = 0u;
        fq_rows_q(&z[FQ_PAPER_THERMAL_30_Q_NX], FQ_PAPER_THERMAL_30_Q_NU, fq_paper_thermal_30_q_NKM, r, FQ_PAPER_THERMAL_30_Q_NY, fq_paper_thermal_30_q_UP, s->up, 1u, 1u,
                  fq_paper_thermal_30_q_U_SHIFT, fq_paper_thermal_30_q_u_max, 1u, &at_limit);
        if (at_limit != 0u) {
            w |= FQ_PAPER_THERMAL_30_Q_STATUS_CMD_SAT;
        }
    }
    if ((w & FQ_PAPER_THERMAL_30_Q_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_thermal_30_q_zero_estimate(s);
        for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NU; i++) {
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        for (i = 0u; i < FQ_PAPER_THERMAL_30_Q_NU; i++) {
            const fq_paper_thermal_30_q_q u = z[FQ_PAPER_THERMAL_30_Q_NX + i];
            out->u[i] = u;
            out->volts[i] = fq_satf_q(fq_rshift_q((int64_t)fq_paper_thermal_30_q_VQ[i] * (int64_t)u, fq_paper_thermal_30_q_V_SHIFT[i]),
                                      INT32_MAX, &clip);
        }
        if (clip != 0u) {
            w |= FQ_PAPER_THERMAL_30_Q_FAULT_STATE_SAT;
        }
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_30_Q_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_THERMAL_30_Q_RAMFUNC void fq_paper_thermal_30_q_update(fq_paper_thermal_30_q_state *s, const fq_paper_thermal_30_q_inputs *in, fq_paper_thermal_30_q_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_THERMAL_30_Q_FAULT_HALT) == 0u) {
        unsigned int clip = 0u;
        uint32_t j;
        fq_paper_thermal_30_q_q *z = s->z;            /* [xh; u] */
        /* correct: xh = xp + M r (a prediction-only step when r = 0) */
        fq_rows_q(z, FQ_PAPER_THERMAL_30_Q_NX, fq_paper_thermal_30_q_M, s->r, FQ_PAPER_THERMAL_30_Q_NY, fq_paper_thermal_30_q_ZX, s->xp, 1u, 1u, fq_paper_thermal_30_q_Z_SHIFT,
                  fq_paper_thermal_30_q_full_scale, 0u, &clip);
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        fq_rows_q(s->xp, FQ_PAPER_THERMAL_30_Q_NX, fq_paper_thermal_30_q_AB, z, FQ_PAPER_THERMAL_30_Q_NX + FQ_PAPER_THERMAL_30_Q_NU, NULL, NULL, 0u, 0u, fq_paper_thermal_30_q_AB_SHIFT,
                  fq_paper_thermal_30_q_full_scale, 0u, &clip);
        for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_THERMAL_30_Q_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        fq_rows_q(s->yp, FQ_PAPER_THERMAL_30_Q_NY, fq_paper_thermal_30_q_YC, s->xp, FQ_PAPER_THERMAL_30_Q_NX, fq_paper_thermal_30_q_YD, s->u_prev, FQ_PAPER_THERMAL_30_Q_NU, 0u,
                  fq_paper_thermal_30_q_YP_SHIFT, fq_paper_thermal_30_q_full_scale, 0u, &clip);
        fq_rows_q(s->up, FQ_PAPER_THERMAL_30_Q_NU, fq_paper_thermal_30_q_NK, s->xp, FQ_PAPER_THERMAL_30_Q_NX, NULL, NULL, 0u, 0u, fq_paper_thermal_30_q_K_SHIFT,
                  fq_paper_thermal_30_q_full_scale, 0u, &clip);
        if (clip != 0u) {
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_THERMAL_30_Q_FAULT_STATE_SAT);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_THERMAL_30_Q_FAULT_STATE_SAT);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_THERMAL_30_Q_RAMFUNC void fq_paper_thermal_30_q_step(fq_paper_thermal_30_q_state *s, const fq_paper_thermal_30_q_inputs *in, fq_paper_thermal_30_q_outputs *out)
{
    fq_paper_thermal_30_q_output(s, in, out);
    fq_paper_thermal_30_q_update(s, in, out);
}
