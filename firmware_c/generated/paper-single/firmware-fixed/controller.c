/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-single
 * design.json:       sha256 fe42dca4dd24568788b97043ecfadc4ffebd254415937133c59757c731d127b1
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_single_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_single_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 1715 (233 in fq_paper_single_q_output: innovation p(2n+m+1), correction
 * 2n(p+1), command m 2n, volts m; 1482 in fq_paper_single_q_update: prediction 2n(2n+m)). See controller.h for the algorithm, the API and the format.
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

const char fq_paper_single_q_design_sha256[65] = "fe42dca4dd24568788b97043ecfadc4ffebd254415937133c59757c731d127b1";
const char fq_paper_single_q_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * RC: -C (design.json active.discrete_model.C), p x 2n, row-scaled for the innovation sum
 * r = RY (y - y_offset) + RC xp + RD u_prev.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_RC[FQ_PAPER_SINGLE_Q_NY][FQ_PAPER_SINGLE_Q_NX] = {
    {
        -12471118, -9384731, 4531750, 1320556, -2510075, 2226205,
        2201170, -1467735, -1473166, -336374, -819688, 549395,
        457529, 1082619, 137897, -823910, -248721, 193012,
        -518132, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0
    },
    {
        -27101000, 12432927, -17072590, -3593739, -5439411, 2077398,
        -4539471, 1904634, -1362729, 3322073, 549842, -612243,
        2153839, 2810285, 1258499, 424438, -34104, -958686,
        -461153, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0,
        0, 0
    }
};

/*
 * RD: -D (design.json active.discrete_model.D), p x m, in the innovation rows' scaling.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_RD[FQ_PAPER_SINGLE_Q_NY][FQ_PAPER_SINGLE_Q_NU] = {
    {
        0
    },
    {
        0
    }
};

/*
 * RY: the unit coefficient of (y - y_offset) in each innovation row's scaling (a power of two).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_RY[FQ_PAPER_SINGLE_Q_NY] = {
    33554432, 33554432
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_R_SHIFT[FQ_PAPER_SINGLE_Q_NY] = {
    23u, 25u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_ZX[FQ_PAPER_SINGLE_Q_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912,
    536870912, 268435456, 268435456, 536870912, 536870912, 536870912, 536870912, 536870912,
    268435456, 268435456, 536870912, 268435456, 536870912, 536870912, 536870912, 536870912,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_M[FQ_PAPER_SINGLE_Q_NX][FQ_PAPER_SINGLE_Q_NY] = {
    {
        206590995, 298740100
    },
    {
        265496296, -365250443
    },
    {
        -220479335, 115187031
    },
    {
        104969801, 44463150
    },
    {
        265291480, 157697387
    },
    {
        118663183, 107796995
    },
    {
        9002036, 284258563
    },
    {
        -355891219, -14126980
    },
    {
        -283829108, 373403025
    },
    {
        -5677658, 341857335
    },
    {
        -697498615, 645432361
    },
    {
        361520745, -351417536
    },
    {
        -21762066, -422144060
    },
    {
        199414398, 600052656
    },
    {
        306067601, 569705949
    },
    {
        -280638189, 304918717
    },
    {
        -706885726, -483546222
    },
    {
        133687423, -485239049
    },
    {
        -414598598, -254358945
    },
    {
        189232894, 663485131
    },
    {
        287543427, -58101331
    },
    {
        28698611, 175222491
    },
    {
        -333027113, 563405585
    },
    {
        297754953, 416947121
    },
    {
        -489807313, 1073636
    },
    {
        -165483786, 461935365
    },
    {
        195551877, -702004560
    },
    {
        385086660, 433649551
    },
    {
        54286120, -649066438
    },
    {
        472435899, -315984154
    },
    {
        -145020412, -37564847
    },
    {
        -144076224, -581995874
    },
    {
        -115169417, -406272261
    },
    {
        82582542, -656167758
    },
    {
        280317505, -252712659
    },
    {
        149544236, 170002399
    },
    {
        -39786364, 299757422
    },
    {
        209459189, 310862255
    }
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_Z_SHIFT[FQ_PAPER_SINGLE_Q_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 30u, 29u, 29u, 29u, 29u, 29u,
    29u, 29u, 28u, 29u, 28u, 29u, 29u, 29u, 28u, 29u, 29u, 28u, 29u, 29u, 29u, 29u,
    28u, 29u, 28u, 29u, 29u, 29u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; u = NK xh.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_NK[FQ_PAPER_SINGLE_Q_NU][FQ_PAPER_SINGLE_Q_NX] = {
    {
        -39878025, 27542133, -7213179, 6274625, -2854748, 2773724,
        -286947, 819626, 1223465, 1159888, -2458082, 897894,
        711130, 91308, -629764, -2170949, -129594, -1230161,
        508282, -38863987, 29549475, -19274298, 1126673, 2527459,
        4241113, 3206240, 28926, 120513, -1646472, 3947539,
        -2025319, -3584430, -3773268, 1142301, -3129167, -143045,
        -528716, 1243260
    }
};

/*
 * K_SHIFT: rounding shift of each command sum to the format of u.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_K_SHIFT[FQ_PAPER_SINGLE_Q_NU] = {
    22u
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
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_AB[FQ_PAPER_SINGLE_Q_NX][FQ_PAPER_SINGLE_Q_NX + FQ_PAPER_SINGLE_Q_NU] = {
    {
        33530798, -40826, 19285, -36, 60, 15,
        -7709, 3296, -6201, -596, 46, -31,
        -14, -21, 217, -33, 25, 527,
        3, 1714813, -1392, 1316, 676, -948,
        -235, -527, 451, -424, -82, -212,
        100, 180, 167, 30, 153, 7,
        73, 1, 2939
    },
    {
        163147, 33409705, 77, 58692, -37754, 24994,
        133, -27, 62, 59, 11554, 5695,
        -343, -11370, -89, -2498, -3, -20,
        -22, 2785, 3423109, 33, 4009, -2580,
        1707, -1287, 678, -359, -666, 792,
        391, -94, -1563, 483, -344, -18,
        -31, 150, -18
    },
    {
        -77062, 77, 33375416, 25074, 59796, -11937,
        60, 71, -63, 100, 3642, 7689,
        1300, 7574, -13, 1391, -42, 111,
        32, -1316, 16, 6843838, 1712, 4085,
        -816, -346, -1050, 348, -1207, 250,
        528, 358, 1041, 75, 192, 327,
        -490, -219, 9
    },
    {
        -36, -234722, -100253, 33012844, 86, -40,
        167500, 32477, 38254, -29695, 149, 49,
        38, -81, 22894, -54, -5723, -38208,
        580, 2703, -8018, -6849, 6817728, -1157,
        -308, 11464, 4447, 2620, -4069, -734,
        -17, -536, 327, 3152, 248, -1579,
        -5278, 160, 45259
    },
    {
        26, 150977, -239113, 73, 32902070, 35,
        12193, 62280, -82897, -33790, 7, 50,
        39, 209, -10403, 86, 2610, -26177,
        -6807, -3793, 5159, -16341, -1157, 6810982,
        451, 833, 8534, -5680, -4631, 280,
        -305, -970, -729, -1432, -427, 719,
        -3616, -1883, -62619
    },
    {
        -147, -399672, 190883, -187, 161, 32773254,
        -11657, 73295, 146084, 14726, -170, 234,
        65, -80, -6060, 295, -719, -31949,
        635, -3762, -13660, 13048, -1231, 1805,
        6800802, -795, 10039, 10012, 2020, 403,
        -445, -502, 196, -836, -1309, -198,
        -4416, 175, -66967
    },
    {
        123559, 30, 111, -167495, -12178, 2895,
        32414595, -21, -156, -93, 110425, 62528,
        -3570, -17617, 243, 485, -16, -244,
        26, 2109, -2574, -1386, -11464, -833,
        199, 6777834, -705, 460, 1731, 7586,
        4299, -981, -2427, -976, 67, -128,
        429, -196, -137
    },
    {
        -211385, 262, 87, -129886, -249141, -73249,
        -128, 32106998, 366, -81, 18797, 196343,
        24744, 78791, -157, -6440, 75, -761,
        -194, -3609, 2713, -8403, -8894, -17068,
        -5020, -1410, 13513039, -1682, 2308, 1293,
        13508, 6817, 10863, 701, -888, -1010,
        1710, 1183, 267
    },
    {
        397092, 192, -248, -153016, 331621, -146096,
        -549, 349, 32000028, -31, -68475, 143420,
        29221, -141184, 18, -6228, -75, -20,
        83, 6789, -2873, 5569, -10482, 22721,
        -10012, 1841, -3365, 6748356, -1038, -4707,
        9869, 8048, -19469, -768, -859, 708,
        -910, -599, -316
    },
    {
        38148, 43, 18, 118715, 135113, -14727,
        -130, -35, -46, 31705001, -41364, -57413,
        59873, -24366, 201, 2777, 180, -468,
        -84, 653, -2664, -9653, 8137, 9263,
        -1010, 3463, 2308, -519, 13458613, -2846,
        -3953, 16498, -3362, -1078, 384, -1088,
        1603, 483, -21
    },
    {
        -222, -185095, -58348, 67, 215, -106,
        -441672, -18830, 68483, 41408, 31192610, -422,
        -99, 48, 126834, 105, -35473, -96983,
        -6038, -3399, -6337, -3997, -2936, 1119,
        403, -30344, -2586, 4707, 5692, 6693161,
        280, 2179, -534, 17537, -526, -9821,
        -13447, -1676, -141354
    },
    {
        -194, -91134, -123060, 179, -62, 143,
        -250127, -196345, -143430, 57421, -408, 30748831,
        -174, 36, -35889, -122, -47242, -312080,
        -8515, 1598, -3126, -8442, -68, -1219,
        -445, -17197, -27016, -9869, 7906, 280,
        6661219, 1296, 85, -4966, 671, -13092,
        -43311, -2368, 43548
    },
    {
        -68, 21876, -83689, 56, -319, 144,
        57051, -98974, -116919, -239374, -234, -657,
        30453018, -110, -29922, -169, 79491, -285395,
        -18911, 2877, 753, -5720, -2144, -3881,
        -502, 3923, -13633, -8048, -32995, 2179,
        1296, 26567654, 1219, -4142, 731, 22047,
        -39634, -5264, 63751
    },
    {
        2396, 728073, -485000, -474, 1559, -203,
        281857, -315170, 564829, 97494, 48, 160,
        -74, 29872249, 44242, -31, -15879, 47552,
        -7568, 5344, 25012, -33326, 2619, -5834,
        392, 19419, -43450, 38939, 13448, -1069,
        170, 2438, 13205674, 6130, -17, -4407,
        6608, -2110, 425388
    },
    {
        -55481, 541, 129, -366215, 166287, 24294,
        1496, -243, -326, 300, -507437, 143553,
        29932, -44203, 29392285, -19859, 66, 497,
        -164, -955, 7720, 2394, -25218, 11457,
        1673, -7812, 2804, -1535, -4314, -35075,
        9931, 8285, -6130, 13137331, -2757, 184,
        -1742, 1064, 123
    },
    {
        123, 159849, -89053, -88, 71, 214,
        -7714, 25723, 24871, -11102, 199, -264,
        -119, -31, 19854, 29115768, 3422, 47314,
        -57367, 4901, 5503, -6129, 1988, -3412,
        -2618, -533, 3552, 1718, -1535, -1051,
        1342, 1461, -17, 2757, 13100828, 952,
        6589, -16005, 428827
    },
    {
        -25330, -1270, -1011, 366344, -166782, 11476,
        -1751, -181, -267, 1557, 567537, 755837,
        -318036, 63482, 277, -13696, 28733998, -94,
        248, -435, -574, 20944, 25261, -11508,
        792, -2044, -8081, 2831, -8703, 39286,
        52368, -88188, 8814, 368, -1904, 26087270,
        -3622, -1609, -105
    },
    {
        -33772, -444, -332, 152874, 104700, 31961,
        -586, -401, -200, -167, 96969, 312088,
        71344, -11880, 94, -11831, -14, 28043142,
        -112, -582, -125, -3924, 10555, 7231,
        2208, 859, 1710, -455, 1603, 6724,
        21655, 19817, -1652, -436, -1647, -453,
        12947857, 546, -39
    },
    {
        -4906, 850, -1219, -74096, 870930, -20145,
        19, -1520, 352, -918, 193063, 272593,
        151362, 60647, -837, 458855, 372, -3232,
        54555723, -88, 9573, -28037, -5132, 60262,
        -1401, -6285, 18926, -4789, 7726, 13410,
        18947, 42108, 8442, 4256, 64019, -3218,
        8740, 51365569, 852
    },
    {
        -924981, -1592753, 752286, -2145, 3490, 827,
        -298850, 127538, -240020, -23060, 2580, -1837,
        -819, -1033, 8291, -1927, 937, 19977,
        98, 33422646, -81506, 77003, 26289, -36876,
        -9143, -30778, 26317, -24758, -4762, -8199,
        3833, 6902, 6441, 1732, 5843, 394,
        4209, 40, 115114
    },
    {
        3180967, -2827140, 3021, 1141616, -734057, 485567,
        3792, -582, 1877, 1691, 222424, 109464,
        -6593, -217488, -2453, -47615, -135, -847,
        -604, 81506, 33255161, 731, 117198, -75406,
        49889, -24956, 13172, -6935, -12865, 23057,
        11371, -2736, -45395, 9233, -9974, -366,
        -662, 2831, -712
    },
    {
        -751124, 1512, -1746557, 243790, 581124, -115924,
        989, 1018, -961, 1418, 35058, 73868,
        12437, 72427, -174, 13245, -625, 1485,
        439, -19251, 183, 33220566, 25023, 59697,
        -11913, -3343, -10163, 3359, -11657, 3636,
        7674, 5189, 15120, 717, 2776, 3103,
        -4674, -2073, 173
    },
    {
        -584, -2282545, -974504, -5273900, 1312, -883,
        1620725, 313691, 369350, -286241, 2068, 931,
        531, -1283, 217989, -781, -54305, -361104,
        5466, 26289, -117198, -100091, 32845460, -11208,
        -3021, 167241, 64819, 38195, -59249, -7066,
        -137, -5137, 3099, 45687, 2364, -22853,
        -76273, 2314, 440582
    },
    {
        334, 1467526, -2323470, 1128, -6348629, 841,
        117789, 601369, -799919, -325526, 447, 555,
        395, 3396, -99013, 1197, 24749, -247258,
        -64027, -36876, 75406, -238787, -11208, 32742909,
        4411, 12135, 124398, -82774, -67435, 2730,
        -2941, -9366, -6866, -20752, -4063, 10406,
        -52239, -27164, -609248
    },
    {
        -3036, -3881093, 1853277, -3950, 3697, -7594325,
        -112704, 707174, 1408639, 141789, -2844, 3931,
        1077, -1369, -57631, 4288, -6815, -301575,
        5987, -36573, -199554, 190603, -12083, 17646,
        32601072, -11572, 146258, 145847, 29407, 3821,
        -4196, -4740, 1814, -12123, -12421, -2862,
        -63790, 2525, -651111
    },
    {
        1198455, 245, 2044, -1620653, -117580, 27897,
        -11063869, -657, -2692, -1043, 1058487, 597876,
        -34053, -167702, 3706, 4602, -381, -4123,
        347, 30778, -24956, -13374, -167241, -12135,
        2893, 32258334, -6872, 4376, 16709, 110254,
        62420, -14215, -35186, -9217, 964, -1283,
        3895, -1855, -2674
    },
    {
        -1023551, 2730, 498, -627220, -1202897, -353256,
        -1624, -7012911, 2927, -276, 89873, 937196,
        117978, 374374, -1163, -30463, 424, -6168,
        -1412, -26317, 13172, -40654, -64819, -124398,
        -36564, -6872, 31949084, -8046, 11145, 9387,
        98002, 49445, 78673, 3314, -6416, -4825,
        7867, 5530, 2593
    },
    {
        3843523, 3375, -4364, -1477411, 3200190, -1408815,
        -9659, 5594, -15056897, -1058, -654699, 1368298,
        278284, -1340783, -416, -58899, -1037, -1597,
        1142, 99032, -27740, 53740, -152778, 331094,
        -145847, 17505, -32184, 31834241, -10103, -68329,
        143162, 116648, -281940, -7437, -12413, 6701,
        -8881, -5631, -6145
    },
    {
        184338, 236, -237, 572003, 650725, -70902,
        -317, 57, -639, -8940183, -197370, -273430,
        284790, -115501, 1397, 13121, 1417, -3424,
        -620, 4762, -12865, -46630, 59249, 67435,
        -7352, 16709, 11145, -2526, 31551579, -20644,
        -28653, 119525, -24326, -5111, 2774, -5065,
        7509, 2247, -201
    },
    {
        -4473, -1782752, -562073, 563, 4522, -1916,
        -4233548, -180224, 654817, 395377, -22778683, -7756,
        -1099, 443, 1196101, 1461, -333305, -907894,
        -56280, -32797, -92230, -58181, -28263, 10922,
        3821, -441018, -37546, 68329, 82576, 31031244,
        2450, 20817, -5113, 253270, -4962, -141627,
        -193656, -24094, -1363047
    },
    {
        -3700, -876010, -1182431, 3475, -1563, 2611,
        -2391714, -1874420, -1368447, 546980, -7564, -26996511,
        -2870, 778, -337600, -1620, -442794, -2913811,
        -79162, 15332, -45486, -122779, -547, -11765,
        -4196, -249681, -392008, -143162, 114613, 2450,
        30575172, 12078, 863, -71637, 6331, -188612,
        -623057, -34020, 418988
    },
    {
        -297, 52441, -200673, 135, -1846, 650,
        135974, -235944, -278404, -569148, -513, -2729,
        -7447390, -257, -70230, -615, 185957, -665144,
        -43881, 6902, 2736, -20754, -5137, -9366,
        -1185, 14215, -49445, -29162, -119525, 5204,
        3020, 30290751, 2902, -14927, 1710, 79360,
        -142464, -18891, 153112
    },
    {
        23392, 3482529, -2319429, -4255, 14202, -1895,
        1341545, -1497536, 2682249, 462215, -142, 1660,
        -256, -17631996, 207113, -306, -74053, 220911,
        -34996, 25762, 181580, -241916, 12396, -27462,
        1814, 140745, -314693, 281940, 97304, -5113,
        863, 11609, 29721266, 44129, -99, -31681,
        47437, -15130, 2036753
    },
    {
        -264797, 5787, 1354, -1743294, 790968, 115645,
        12327, -1860, -3721, 1935, -2392923, 675186,
        140530, -206833, -19876922, -92565, 691, 3582,
        -1153, -6927, 36932, 11468, -182748, 83009,
        12123, -36870, 13256, -7437, -20444, -253270,
        71637, 59709, -44129, 29233612, -19818, 964,
        -8062, 4913, 1188
    },
    {
        1305, 761468, -424145, -598, 157, 1576,
        -36484, 121580, 117506, -52432, 1317, -1628,
        -868, -310, 92532, -21165213, 15889, 218794,
        -264197, 23373, 39896, -44417, 9455, -16253,
        -12421, -3858, 25663, 12413, -11097, -4962,
        6331, 6841, -99, 19818, 28966611, 6834,
        47216, -114529, 2044956
    },
    {
        -60275, -6178, -4445, 869042, -395117, 27140,
        -8739, -1577, -757, 6539, 1333087, 1771061,
        -744082, 147983, 1423, -31808, -11468818, -1680,
        872, -1576, -1462, 49653, 91412, -41622,
        2862, -5132, -19298, 6701, -20260, 141627,
        188612, -317439, 31681, 964, -6834, 28566025,
        -8691, -3701, -509
    },
    {
        -160052, -4304, -3387, 722521, 494462, 150879,
        -5417, -3572, -2095, -1252, 453846, 1456963,
        332535, -55170, 676, -54717, -267, -26127906,
        -858, -4209, -662, -18695, 76273, 52239,
        15948, 3895, 7867, -2220, 7509, 48414,
        155764, 142464, -11859, -2015, -11804, -2173,
        27878744, 2469, -380
    },
    {
        -11514, 4444, -6503, -174238, 2047698, -47228,
        -778, -5662, 787, -3553, 449643, 633717,
        351308, 140354, -2923, 1056495, 1302, -12460,
        -29627262, -320, 22651, -66334, -18513, 217315,
        -5050, -14840, 44243, -11262, 17980, 48189,
        68041, 151125, 30261, 9827, 229059, -7403,
        19752, 54235046, 4108
    }
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const uint_least8_t fq_paper_single_q_AB_SHIFT[FQ_PAPER_SINGLE_Q_NX] = {
    25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 25u, 24u, 25u, 25u, 25u, 25u, 25u,
    25u, 24u, 26u, 25u, 26u, 25u, 25u, 25u, 25u, 24u, 25u, 25u, 25u, 25u, 25u, 25u,
    26u, 25u, 26u, 25u, 25u, 26u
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
 * it is invalid.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int64_t fq_paper_single_q_y_range[FQ_PAPER_SINGLE_Q_NY] = {
    INT64_C(2147483648), INT64_C(2147483648)
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
FQ_PAPER_SINGLE_Q_DATA_SECTION static const int32_t fq_paper_single_q_u_max[FQ_PAPER_SINGLE_Q_NU] = {
    1073741824
};

FQ_PAPER_SINGLE_Q_CODE_SECTION void fq_paper_single_q_init(fq_paper_single_q_state *s)
{
    fq_paper_single_q_reset(s);
}

/* zero estimate and held command (the faults and counters are kept) */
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
    uint32_t j;
    fq_paper_single_q_q r[FQ_PAPER_SINGLE_Q_NY];            /* innovation (zero when the sample is dropped) */
    fq_paper_single_q_q *z = s->z;                /* [xh; u]: corrected estimate, then the command */

    for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
        r[i] = 0;
    }
    if ((w == 0u) && (out->invalid == 0u)) {
        /* r = (y - y_offset) - C xp - D u_prev (RC = -C, RD = -D) */
        for (i = 0u; i < FQ_PAPER_SINGLE_Q_NY; i++) {
            const fq_paper_single_q_q d = fq_satf_q((int64_t)in->y[i] - (int64_t)fq_paper_single_q_y_offset[i], INT32_MAX, &clip);
            const int64_t acc = (fq_dot_q(fq_paper_single_q_RC[i], s->xp, FQ_PAPER_SINGLE_Q_NX)
                                 + fq_dot_q(fq_paper_single_q_RD[i], s->u_prev, FQ_PAPER_SINGLE_Q_NU))
                                + ((int64_t)fq_paper_single_q_RY[i] * (int64_t)d);
            r[i] = fq_satf_q(fq_rshift_q(acc, fq_paper_single_q_R_SHIFT[i]), INT32_MAX, &clip);
        }
    }
    /* correct: xh = xp + M r (a prediction-only step when r = 0) */
    for (j = 0u; j < FQ_PAPER_SINGLE_Q_NX; j++) {
        const int64_t acc = ((int64_t)fq_paper_single_q_ZX[j] * (int64_t)s->xp[j])
                            + fq_dot_q(fq_paper_single_q_M[j], r, FQ_PAPER_SINGLE_Q_NY);
        z[j] = fq_satf_q(fq_rshift_q(acc, fq_paper_single_q_Z_SHIFT[j]), INT32_MAX, &clip);
    }
    /* command: u = sat(-K xh) (NK = -K) */
    for (i = 0u; i < FQ_PAPER_SINGLE_Q_NU; i++) {
        unsigned int at_limit = 0u;
        z[FQ_PAPER_SINGLE_Q_NX + i] = fq_satf_q(fq_rshift_q(fq_dot_q(fq_paper_single_q_NK[i], z, FQ_PAPER_SINGLE_Q_NX), fq_paper_single_q_K_SHIFT[i]),
                                   fq_paper_single_q_u_max[i], &at_limit);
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
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        for (j = 0u; j < FQ_PAPER_SINGLE_Q_NX; j++) {
            s->xp[j] = fq_satf_q(fq_rshift_q(fq_dot_q(fq_paper_single_q_AB[j], s->z, FQ_PAPER_SINGLE_Q_NX + FQ_PAPER_SINGLE_Q_NU),
                                             fq_paper_single_q_AB_SHIFT[j]), INT32_MAX, &clip);
        }
        for (j = 0u; j < FQ_PAPER_SINGLE_Q_NU; j++) {
            s->u_prev[j] = s->z[FQ_PAPER_SINGLE_Q_NX + j];
        }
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
