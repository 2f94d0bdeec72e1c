/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-dual
 * design.json:       sha256 3a91275c08a229411743238de5a1f30c2c6632f2ce6d3b512488b00969aa6eeb
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_dual_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_dual_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 1052 (12 in fq_paper_dual_q_output: innovation 2p, command
 * m(p+1), volts m; 1040 in fq_paper_dual_q_update: correction 2n(p+1), prediction 2n(2n+m), predicted
 * reading p(2n+m), predicted command m 2n). See controller.h for the algorithm, the API and the format.
 *
 * Coefficient tables are row-scaled: row j of a table multiplies inputs of fraction bits f_l
 * by integers q_jl = round(a_jl 2^(F_j - f_l)), so every product of the row carries F_j
 * fraction bits, the 64-bit sum is exact and cannot overflow (|q_jl| <= 2^62 / (n 2^31) for
 * n terms), and the row's _SHIFT entry (F_j minus the output's fraction bits) rounds it to
 * the output format (codegen/fixed_point.py).
 */
#include "fq_paper_dual_q_controller.h"
#define FQ_INTEGER_ONLY
#include "fq_util.h"

const char fq_paper_dual_q_design_sha256[65] = "3a91275c08a229411743238de5a1f30c2c6632f2ce6d3b512488b00969aa6eeb";
const char fq_paper_dual_q_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * RY: the unit coefficient of d = y - y_offset in each innovation row's scaling (a power of two);
 * r = RY d + RYP yp.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_RY[FQ_PAPER_DUAL_Q_NY] = {
    1073741824, 1073741824
};

/*
 * RYP: minus the unit coefficient of the predicted reading yp in each innovation row's scaling.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_RYP[FQ_PAPER_DUAL_Q_NY] = {
    -268435456, -536870912
};

/*
 * R_SHIFT: rounding shift of each innovation sum to the format of r.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_R_SHIFT[FQ_PAPER_DUAL_Q_NY] = {
    27u, 26u
};

/*
 * UP: the unit coefficient of the predicted command up in each command row's scaling (a power of two).
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_UP[FQ_PAPER_DUAL_Q_NU] = {
    536870912, 536870912
};

/*
 * NKM: -K M (the LQR gain times the estimator gain, design.json active.lqr.K and
 * active.observer.M, product in double), m x p, row-scaled; u = sat(UP up + NKM r) = sat(-K xh).
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_NKM[FQ_PAPER_DUAL_Q_NU * FQ_PAPER_DUAL_Q_NY] = {
    /* row 0 */
    -21507069, -40316836,
    /* row 1 */
    -83258574, 32400516
};

/*
 * U_SHIFT: rounding shift of each command sum to the format of u.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_U_SHIFT[FQ_PAPER_DUAL_Q_NU] = {
    24u, 23u
};

/*
 * ZX: the unit coefficient of xp in each correction row's scaling (a power of two).
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_ZX[FQ_PAPER_DUAL_Q_NX] = {
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 268435456,
    536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 536870912, 268435456,
    536870912, 536870912, 268435456, 536870912, 268435456, 536870912, 268435456, 536870912,
    536870912, 536870912, 536870912, 536870912
};

/*
 * M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;
 * xh = ZX xp + M r.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_M[FQ_PAPER_DUAL_Q_NX * FQ_PAPER_DUAL_Q_NY] = {
    /* row 0 */
    241745428, 76260847,
    /* row 1 */
    -313455940, 111799431,
    /* row 2 */
    550215310, 12976741,
    /* row 3 */
    518731008, 37272662,
    /* row 4 */
    77343102, 46039521,
    /* row 5 */
    547571585, 127145583,
    /* row 6 */
    286201564, 72463724,
    /* row 7 */
    559322826, -35964217,
    /* row 8 */
    -156615146, -312703277,
    /* row 9 */
    177439306, -354893339,
    /* row 10 */
    587981358, -121965801,
    /* row 11 */
    437614782, -2873074,
    /* row 12 */
    635092107, 124665561,
    /* row 13 */
    545811901, 291823000,
    /* row 14 */
    221105455, 196332152,
    /* row 15 */
    -374634003, 30093398,
    /* row 16 */
    1059438, -113279622,
    /* row 17 */
    -162235714, 296603083,
    /* row 18 */
    368226010, 32691116,
    /* row 19 */
    -483837733, 16350771,
    /* row 20 */
    -451163396, 99067400,
    /* row 21 */
    -236632144, -6033021,
    /* row 22 */
    -369691045, -487580872,
    /* row 23 */
    -263097172, 225321583,
    /* row 24 */
    -520675822, -116521202,
    /* row 25 */
    341637256, 299046273,
    /* row 26 */
    -320859320, -346611856,
    /* row 27 */
    -121587739, -105353456
};

/*
 * Z_SHIFT: rounding shift of each correction sum to the format of xh.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_Z_SHIFT[FQ_PAPER_DUAL_Q_NX] = {
    29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 28u, 29u, 29u, 29u, 28u,
    29u, 29u, 28u, 29u, 28u, 28u, 29u, 28u, 29u, 29u, 29u, 29u
};

/*
 * YC: C (design.json active.discrete_model.C), p x 2n, row-scaled for the predicted reading
 * yp = YC xp + YD u (computed by the update for the next output).
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_YC[FQ_PAPER_DUAL_Q_NY * FQ_PAPER_DUAL_Q_NX] = {
    /* row 0 */
    40815694, -23899987, 5997880, 905416, 10073484, -3516843,
    -3895977, -2836862, 465580, -226210, -3827198, 174751,
    -953842, -1896279, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0,
    /* row 1 */
    50299977, 26124221, -14067683, 6617152, 11136815, -1173945,
    4035358, 300098, -2137641, 2450621, 26668, 4807143,
    -3253924, -3217849, 0, 0, 0, 0,
    0, 0, 0, 0, 0, 0,
    0, 0, 0, 0
};

/*
 * YD: D (design.json active.discrete_model.D), p x m, in the predicted-reading rows' scaling.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_YD[FQ_PAPER_DUAL_Q_NY * FQ_PAPER_DUAL_Q_NU] = {
    /* row 0 */
    0, 0,
    /* row 1 */
    0, 0
};

/*
 * YP_SHIFT: rounding shift of each predicted-reading sum to the format of yp.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_YP_SHIFT[FQ_PAPER_DUAL_Q_NY] = {
    26u, 27u
};

/*
 * NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; up = NK xp.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_NK[FQ_PAPER_DUAL_Q_NU * FQ_PAPER_DUAL_Q_NX] = {
    /* row 0 */
    -40695880, -18981710, 2419379, 4663131, -3595469, 1135226,
    42276, -886470, -595831, -458333, 566258, -785874,
    221363, -473138, 990811, 9813364, -4652602, -2920256,
    14116131, 5674369, 1957532, 2443281, 2023948, 56276,
    -3575876, -2345236, 523615, 150449,
    /* row 1 */
    -37731771, -5617000, 2271331, -397130, -752950, 429301,
    612864, -1139583, 409910, 470008, -979131, 1334737,
    403604, 12181, 51753858, 49008458, -14384485, -5028269,
    13095771, -3529767, -2436024, 8982168, 766554, -1339345,
    3958572, -1767332, -3443318, 4720588
};

/*
 * K_SHIFT: rounding shift of each predicted-command sum to the format of up.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_K_SHIFT[FQ_PAPER_DUAL_Q_NU] = {
    27u, 28u
};

/*
 * VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_VQ[FQ_PAPER_DUAL_Q_NU] = {
    2097152000, 2097152000
};

/*
 * V_SHIFT: rounding shift of each volts product to the format of volts.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_V_SHIFT[FQ_PAPER_DUAL_Q_NU] = {
    30u, 30u
};

/*
 * AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;
 * xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_AB[FQ_PAPER_DUAL_Q_NX * (FQ_PAPER_DUAL_Q_NX + FQ_PAPER_DUAL_Q_NU)] = {
    /* row 0 */
    67061331, 90519, -18094, -13150, 8693, -1178,
    -7089, 1213, 7537, 1309, -1757, -1373,
    -463, 973, 3429584, 1756, -1411, -122,
    -25, -2298, -436, -30, 1066, 153,
    107, 88, 5, 47, 3403, 2380,
    /* row 1 */
    -362092, 66825775, -8098, -104115, 134528, -31214,
    -10085, 37945, 11060, 3099, 25595, -1278,
    841, 23984, -8841, 6849339, -1031, -1738,
    7330, -4358, 216, 1901, 347, 0,
    2505, 91, -250, 3743, -1963, -17569,
    /* row 2 */
    289287, 33133, 66735920, -159614, -245699, -23310,
    -23176, -38438, -12646, -3827, 10064, -13798,
    -31050, -29609, 4231, 172, 13684791, -3348,
    -14056, -4815, -3424, -2754, 203, -1848,
    688, -2385, -5126, -3595, 602, -7995,
    /* row 3 */
    209688, 416384, 159309, 66155789, -22758, 12612,
    184544, -329015, 861, 8027, -39443, 18438,
    12579, -28052, 6188, 21475, 15075, 6823105,
    -3451, -1587, 9874, -10882, 176, 517,
    -1781, 3507, 361, -3123, 37842, -29453,
    /* row 4 */
    -138302, -538080, 245752, 23179, 65912066, 11698,
    63062, 164206, 121678, 53785, 18416, -3122,
    -14397, 38009, -4822, -22093, 19510, -156,
    13631925, 1052, 3876, 3658, 14420, 3452,
    -1078, -824, -4777, 3411, -36764, 19506,
    /* row 5 */
    79134, 499329, 93278, -50914, -46640, 65597121,
    -44136, -629563, 65219, 6881, 3423, 33859,
    -1591, 7854, -15664, 16684, 3133, -5042,
    -4289, 27207032, -1840, -18048, 10685, -340,
    -672, 6973, -1270, 603, -106771, -47183,
    /* row 6 */
    452711, 161053, 93028, -737329, -251250, 43663,
    64847064, -64514, -451, -16151, -543682, 84779,
    42630, -22399, 8501, 12685, -959, -30713,
    -18933, 8342, 13555207, -1838, -2834, -2538,
    -33869, 11664, 5558, -3217, -14549, -16589,
    /* row 7 */
    -18263, -151297, 38574, 329101, -164142, 157149,
    16624, 64325279, 9165, 18211, -13272, -133340,
    -116225, 31521, -883, -2778, -214, 11642,
    -15145, 25024, 1323, 6758175, 2293, 1049,
    -1325, -15535, -16232, 3616, 1755, -26281,
    /* row 8 */
    -1928086, -702432, 199037, -12674, -1945295, -262015,
    2126, -151097, 63774663, -208, -332618, 15091,
    81755, 703912, -31892, -42495, 28946, -198,
    -151241, -28972, -5384, -1052, 26967919, -790,
    -22434, 3763, 14235, 88631, 4867, 56023,
    /* row 9 */
    -337749, -195163, 64999, -128450, -860332, -27120,
    65473, -292825, -873, 63450329, -190573, 125955,
    -263977, 240848, -1770, -13384, -20653, -4652,
    -62666, -10159, -1198, -11653, -1667, 13459924,
    -14010, 11853, -31196, 27931, 34183, 128639,
    /* row 10 */
    109636, -412205, -39703, 155273, -73005, -3101,
    542739, 52407, 82791, 47558, 62351534, 8456,
    -31032, 56402, 5470, -8209, -2739, 7144,
    -14269, -2219, 40731, 979, 11598, 3044,
    13382398, 394, -5188, 10399, 121336, -98183,
    /* row 11 */
    341115, 77901, 221848, -292934, 50784, -135405,
    -339443, 2126277, -15158, -124332, -31792, 61702920,
    76380, -73824, 14528, 6874, 11350, -6200,
    355, -9414, -23313, 84228, -400, -11286,
    -3736, 26672647, 4484, -12780, 119430, -40809,
    /* row 12 */
    116333, -52230, 499281, -194330, 235972, 8585,
    -169831, 1859910, -82169, 263077, 125543, -75988,
    61091892, -69363, 4155, -7527, 27477, -12047,
    -5829, -2957, -12293, 63055, -8377, 20683,
    6842, -16524, 26589299, -6387, -33496, 131106,
    /* row 13 */
    -233344, -1535157, 471389, 445482, -595221, -30142,
    89123, -500561, -702399, -239631, -227844, 74884,
    68792, 59277113, -6702, -45849, 36143, 18208,
    -55181, -6036, 5895, -20135, -105294, -19157,
    -10583, 7803, 12709, 26345861, 59223, -265792,
    /* row 14 */
    -1860460, 3529987, -705709, -512508, 338920, -44686,
    -275291, 48494, 291714, 50441, -68585, -53624,
    -17959, 38375, 66843561, 128787, -79143, -13483,
    10595, -92673, -26419, -333, 61528, 7698,
    1839, -246, -1016, 4449, 132953, 92966,
    /* row 15 */
    -7064140, -5532244, -155927, -2025315, 2615462, -606171,
    -195534, 735668, 214508, 60297, 491393, -25239,
    16353, 458297, -232756, 66573238, -25435, -68529,
    232362, -126349, -2489, 49610, 21445, 2061,
    65646, 40, -3754, 104394, -38247, -343006,
    /* row 16 */
    2819620, 325955, -3638700, -1553170, -2387378, -226401,
    -224246, -371520, -123111, -35901, 97690, -132331,
    -297223, -283532, 65377, 7230, 66408042, -59189,
    -218673, -62407, -41017, -33184, -6444, -19227,
    10055, -32307, -70315, -54494, 6023, -77859,
    /* row 17 */
    4079130, 8107842, 3097029, -18572554, -438089, 242389,
    3573132, -6358405, 17164, 154582, -763889, 355289,
    245025, -537036, 155386, 557031, 399584, 65838867,
    -82169, -14247, 314936, -320987, 4552, 15354,
    -60857, 92613, 23849, -97767, 736608, -573179,
    /* row 18 */
    -1343359, -5234527, 2389633, 226204, -11655596, 113587,
    610647, 1585170, 1174044, 518259, 177127, -29740,
    -136480, 365913, -58402, -304842, 271835, 2352,
    65618483, 18064, 58644, 62843, 221093, 51401,
    -4359, -10062, -55827, 58359, -357617, 189908,
    /* row 19 */
    381129, 2424516, 452723, -248886, -225785, -7348679,
    -214249, -3039021, 313729, 33210, 17138, 162418,
    -6328, 38153, -72806, 122780, 30845, -28750,
    -28604, 65237644, -16320, -140048, 73537, -507,
    -2666, 45046, -6614, 5559, -518902, -229218,
    /* row 20 */
    4386454, 1564003, 898353, -7138696, -2425286, 420647,
    -21956970, -610505, -4574, -154950, -5213447, 810666,
    408124, -213721, 120281, 149827, 21690, -421265,
    -267403, 110078, 64518156, -28380, -27749, -29962,
    -509124, 169310, 82228, -46053, -143201, -159270,
    /* row 21 */
    -350628, -2916415, 745058, 6363785, -3175126, 3032981,
    324923, -53976021, 174034, 348366, -255779, -2550179,
    -2217044, 600367, -20280, -104294, 21799, 335848,
    -403369, 694993, 36817, 63967227, 56512, 32415,
    -34467, -478190, -468558, 111858, 33563, -510945,
    /* row 22 */
    -9320415, -3395270, 959871, -57747, -9387361, -1263829,
    8573, -733276, -16141526, -4111, -1591968, 71972,
    389403, 3338605, -235210, -264402, 173319, -1947,
    -1058060, -228003, -25735, -17834, 63469620, -3951,
    -163877, 23169, 96084, 661906, 24747, 269173,
    /* row 23 */
    -3262249, -1879664, 624097, -1238292, -8293572, -261686,
    628519, -2819322, -14479, -35375073, -1821389, 1206288,
    -2514071, 2284849, -45477, -161990, -177698, -66486,
    -894556, -116301, 10399, -161671, -17034, 63129281,
    -198891, 198815, -477152, 429860, 331513, 1241924,
    /* row 24 */
    1062069, -3969235, -380431, 1483588, -709782, -29077,
    5200754, 496530, 789463, 453244, -45870568, 82463,
    -293141, 531168, 62063, -148621, -39827, 94807,
    -162361, -23398, 574963, 18185, 167197, 45240,
    62013682, 9579, -70597, 137575, 1170063, -947126,
    /* row 25 */
    1638830, 370504, 1066379, -1395293, 242853, -645460,
    -1624505, 10154052, -71689, -590371, -147374, -26016717,
    360677, -346181, 84279, 39605, 92101, -54392,
    10186, -90724, -169334, 583943, -6937, -75104,
    -23219, 61353066, 47078, -85963, 574593, -196771,
    /* row 26 */
    559080, -255265, 2396112, -921679, 1127409, 45200,
    -809985, 8869191, -391144, 1251488, 597519, -360927,
    -28910407, -326752, 24876, -40633, 216408, -74130,
    11870, -11031, -87684, 459560, -67890, 143590,
    53978, -104816, 60747783, -53900, -160882, 629920,
    /* row 27 */
    -1084971, -7319073, 2249103, 2121488, -2816810, -141612,
    422326, -2372365, -3329286, -1134230, -1076216, 354231,
    323635, -37457387, -41710, -349590, 252955, 124868,
    -364205, -39062, 43292, -138636, -741219, -132104,
    -89091, 62621, 83866, 58972431, 283433, -1271466
};

/*
 * AB_SHIFT: rounding shift of each prediction sum to the format of xp.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const uint_least8_t fq_paper_dual_q_AB_SHIFT[FQ_PAPER_DUAL_Q_NX] = {
    26u, 26u, 26u, 26u, 26u, 26u, 26u, 25u, 26u, 26u, 26u, 27u, 26u, 26u, 26u, 26u,
    26u, 26u, 26u, 26u, 26u, 27u, 25u, 27u, 26u, 26u, 26u, 26u
};

/*
 * y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,
 * zeros when absent), in the readings' formats; subtracted from every reading.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_y_offset[FQ_PAPER_DUAL_Q_NY] = {
    0, 0
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range) in
 * the reading's format (nearest code, at most 2^31: then every code is in range); |y| beyond
 * it is invalid. Each reading's format reaches at least 2 x its range
 * (manifest.json fixed_point.input_full_scale): a reading beyond the range is caught here
 * before it saturates.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int64_t fq_paper_dual_q_y_range[FQ_PAPER_DUAL_Q_NY] = {
    INT64_C(687194767), INT64_C(687194767)
};

/*
 * u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero.
 */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_u_max[FQ_PAPER_DUAL_Q_NU] = {
    1073741824, 1073741824
};

/* the limit of a state or reading row: full scale (fq_rows_q clamps every row to a limit) */
FQ_PAPER_DUAL_Q_DATA_SECTION static const int32_t fq_paper_dual_q_full_scale[1] = { INT32_MAX };

FQ_PAPER_DUAL_Q_CODE_SECTION void fq_paper_dual_q_init(fq_paper_dual_q_state *s)
{
    fq_paper_dual_q_reset(s);
}

/* zero estimate and held command, so yp = 0 and up = 0 (the faults and counters are kept) */
static void fq_paper_dual_q_zero_estimate(fq_paper_dual_q_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_DUAL_Q_NX + FQ_PAPER_DUAL_Q_NU); j++) {
        s->z[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_Q_NX; j++) {
        s->xp[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_Q_NU; j++) {
        s->u_prev[j] = 0;
        s->up[j] = 0;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_Q_NY; j++) {
        s->yp[j] = 0;
        s->r[j] = 0;
    }
}

FQ_PAPER_DUAL_Q_CODE_SECTION void fq_paper_dual_q_reset(fq_paper_dual_q_state *s)
{
    uint32_t i;
    fq_paper_dual_q_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_DUAL_Q_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings (in.valid and the range): .invalid, the run counters, sensor fault bits */
static unsigned int fq_paper_dual_q_check_inputs(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_DUAL_Q_NY; i++) {
        const int64_t y = (int64_t)in->y[i];
        const unsigned int flagged = ((unsigned int)in->valid >> i) & 1u;
        if ((flagged == 0u) || (y > fq_paper_dual_q_y_range[i]) || (y < -fq_paper_dual_q_y_range[i])) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_DUAL_Q_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_DUAL_Q_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_DUAL_Q_RAMFUNC void fq_paper_dual_q_output(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out)
{
    unsigned int w = fq_paper_dual_q_check_inputs(s, in, out);
    unsigned int clip = 0u;
    uint32_t i;
    fq_paper_dual_q_q *r = s->r;                /* innovation (zero when the sample is dropped) */
    fq_paper_dual_q_q *z = s->z;                /* [xh; u]: the command here, the corrected estimate in the update */

    for (i = 0u; i < FQ_PAPER_DUAL_Q_NY; i++) {
        r[i] = 0;
    }
    if ((w == 0u) && (out->invalid == 0u)) {
        /* r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update (RYP = -1 scaled) */
        for (i = 0u; i < FQ_PAPER_DUAL_Q_NY; i++) {
            const fq_paper_dual_q_q d = fq_satf_q((int64_t)in->y[i] - (int64_t)fq_paper_dual_q_y_offset[i], INT32_MAX, &clip);
            const int64_t acc = ((int64_t)fq_paper_dual_q_RY[i] * (int64_t)d) + ((int64_t)fq_paper_dual_q_RYP[i] * (int64_t)s->yp[i]);
            r[i] = fq_satf_q(fq_rshift_q(acc, fq_paper_dual_q_R_SHIFT[i]), INT32_MAX, &clip);
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (NKM = -K M; r = 0: u = sat(up)) */
    {
        unsigned int at_limit = 0u;
        fq_rows_q(&z[FQ_PAPER_DUAL_Q_NX], FQ_PAPER_DUAL_Q_NU, fq_paper_dual_q_NKM, r, FQ_PAPER_DUAL_Q_NY, fq_paper_dual_q_UP, s->up, 1u, 1u,
                  fq_paper_dual_q_U_SHIFT, fq_paper_dual_q_u_max, 1u, &at_limit);
        if (at_limit != 0u) {
            w |= FQ_PAPER_DUAL_Q_STATUS_CMD_SAT;
        }
    }
    if ((w & FQ_PAPER_DUAL_Q_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_dual_q_zero_estimate(s);
        for (i = 0u; i < FQ_PAPER_DUAL_Q_NU; i++) {
            out->u[i] = 0;
            out->volts[i] = 0;
        }
    } else {
        for (i = 0u; i < FQ_PAPER_DUAL_Q_NU; i++) {
            const fq_paper_dual_q_q u = z[FQ_PAPER_DUAL_Q_NX + i];
            out->u[i] = u;
            out->volts[i] = fq_satf_q(fq_rshift_q((int64_t)fq_paper_dual_q_VQ[i] * (int64_t)u, fq_paper_dual_q_V_SHIFT[i]),
                                      INT32_MAX, &clip);
        }
        if (clip != 0u) {
            w |= FQ_PAPER_DUAL_Q_FAULT_STATE_SAT;
        }
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_DUAL_Q_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_DUAL_Q_RAMFUNC void fq_paper_dual_q_update(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_DUAL_Q_FAULT_HALT) == 0u) {
        unsigned int clip = 0u;
        uint32_t j;
        fq_paper_dual_q_q *z = s->z;            /* [xh; u] */
        /* correct: xh = xp + M r (a prediction-only step when r = 0) */
        fq_rows_q(z, FQ_PAPER_DUAL_Q_NX, fq_paper_dual_q_M, s->r, FQ_PAPER_DUAL_Q_NY, fq_paper_dual_q_ZX, s->xp, 1u, 1u, fq_paper_dual_q_Z_SHIFT,
                  fq_paper_dual_q_full_scale, 0u, &clip);
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        fq_rows_q(s->xp, FQ_PAPER_DUAL_Q_NX, fq_paper_dual_q_AB, z, FQ_PAPER_DUAL_Q_NX + FQ_PAPER_DUAL_Q_NU, NULL, NULL, 0u, 0u, fq_paper_dual_q_AB_SHIFT,
                  fq_paper_dual_q_full_scale, 0u, &clip);
        for (j = 0u; j < FQ_PAPER_DUAL_Q_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_DUAL_Q_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        fq_rows_q(s->yp, FQ_PAPER_DUAL_Q_NY, fq_paper_dual_q_YC, s->xp, FQ_PAPER_DUAL_Q_NX, fq_paper_dual_q_YD, s->u_prev, FQ_PAPER_DUAL_Q_NU, 0u,
                  fq_paper_dual_q_YP_SHIFT, fq_paper_dual_q_full_scale, 0u, &clip);
        fq_rows_q(s->up, FQ_PAPER_DUAL_Q_NU, fq_paper_dual_q_NK, s->xp, FQ_PAPER_DUAL_Q_NX, NULL, NULL, 0u, 0u, fq_paper_dual_q_K_SHIFT,
                  fq_paper_dual_q_full_scale, 0u, &clip);
        if (clip != 0u) {
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_DUAL_Q_FAULT_STATE_SAT);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_DUAL_Q_FAULT_STATE_SAT);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_DUAL_Q_RAMFUNC void fq_paper_dual_q_step(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out)
{
    fq_paper_dual_q_output(s, in, out);
    fq_paper_dual_q_update(s, in, out);
}
