/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 4a4d7c630f77f5c99b79f329f3f62077b23d9df59f34a199167c6f7d41b21793
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_30_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_30_f`.
 *
 * Multiply-adds per step: 984 (4 in fq_paper_thermal_30_f_output: the command up - KM r;
 * 980 in fq_paper_thermal_30_f_update: correction, prediction and the precomputed yp = C xp + D u,
 * up = -K xp); structural zeros of the tables are skipped at generation time. See
 * fq_paper_thermal_30_f_controller.h for the algorithm and the API.
 */
#include "fq_paper_thermal_30_f_controller.h"
#include "fq_util.h"

const char fq_paper_thermal_30_f_design_sha256[65] = "4a4d7c630f77f5c99b79f329f3f62077b23d9df59f34a199167c6f7d41b21793";
const char fq_paper_thermal_30_f_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * AB: the prediction matrices side by side, [Ad | Bd], 2n x (2n+m), row-major:
 * Ad discrete state matrix (design.json active.discrete_model.A, 2n x 2n) and Bd input
 * matrix (design.json active.discrete_model.B, 2n x m); ZOH at the sample period;
 * state [q, dq/dt] modal, mass-normalised; input u = V / V_max per patch.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_AB[FQ_PAPER_THERMAL_30_F_NX][FQ_PAPER_THERMAL_30_F_NX + FQ_PAPER_THERMAL_30_F_NU] = {
    {
        9.99727249e-01f, -2.14043492e-03f, -4.58965718e-04f, 3.24480003e-04f,
        -6.27551926e-04f, 7.59347458e-04f, -7.86604884e-04f, 2.78269290e-04f,
        9.70258334e-05f, -1.02677231e-03f, -2.02656993e-05f, 5.51802368e-05f,
        1.81124022e-04f, -7.32862449e-04f, 9.98622127e-05f, -8.41894732e-08f,
        -1.77844992e-08f, 2.80455943e-08f, -2.97893461e-08f, -3.42672415e-08f,
        -2.22094840e-08f, 4.99324404e-09f, 2.95338709e-09f, -4.44048425e-08f,
        7.64398678e-09f, 2.85181034e-09f, 8.81694096e-09f, -3.14695043e-08f,
        7.22151228e-08f, 4.29754721e-08f
    },
    {
        1.40927406e-03f, 9.97151434e-01f, -2.28992998e-04f, 2.22067232e-03f,
        -2.58534751e-03f, 1.75180798e-03f, 1.36075527e-04f, -8.52088619e-04f,
        -3.08153394e-05f, -1.11894892e-03f, -1.49739801e-03f, -5.25753305e-04f,
        1.38262491e-04f, -2.19649496e-03f, 3.40792319e-08f, 9.97537936e-05f,
        8.24993673e-09f, 9.04487578e-08f, -1.09556183e-07f, 6.23168006e-08f,
        -4.37607213e-08f, -4.90141316e-10f, -2.78635071e-09f, -5.47340875e-08f,
        -3.88405574e-08f, -1.48079868e-08f, 1.22320625e-08f, -8.42051406e-08f,
        4.60525555e-08f, -1.12438933e-07f
    },
    {
        3.39283841e-04f, -3.42739571e-04f, 9.96940434e-01f, -2.08245078e-03f,
        -2.42844480e-03f, -1.82456148e-04f, 7.10173917e-04f, 5.90997573e-04f,
        -2.99878098e-04f, -5.32376172e-04f, 4.66962752e-04f, -4.36854716e-05f,
        -1.48523797e-03f, -8.74065852e-04f, 8.81862583e-09f, 4.45221637e-09f,
        9.96860254e-05f, -6.95905413e-08f, -8.98780570e-08f, -5.87357496e-09f,
        2.15347846e-08f, 2.74402918e-08f, 3.70035842e-08f, -2.27898944e-08f,
        1.79140329e-08f, 3.24694649e-09f, -5.01475448e-08f, -3.22628111e-08f,
        1.21171180e-08f, -2.57250274e-08f
    },
    {
        -6.86820058e-05f, -2.29661749e-03f, 1.75278261e-03f, 9.87073064e-01f,
        -1.57660397e-04f, -2.27831151e-06f, 2.58223363e-03f, 4.45954688e-03f,
        -1.04166404e-03f, 1.65775570e-03f, -1.16403804e-04f, 7.55583576e-04f,
        -1.01824524e-03f, 1.14382838e-03f, 1.48925086e-08f, -6.02269026e-08f,
        5.82695385e-08f, 9.93627036e-05f, -3.41402107e-08f, -1.54522528e-09f,
        8.90732963e-08f, 1.61983991e-07f, -4.10435845e-08f, 7.33804626e-08f,
        3.31303980e-08f, 5.22867705e-09f, -3.23858593e-08f, 4.47396999e-08f,
        1.41187243e-07f, -9.45134460e-08f
    },
    {
        -5.27572811e-05f, 2.27496470e-03f, 2.18878756e-03f, -7.04461563e-05f,
        9.84563112e-01f, 1.14317163e-05f, 2.13017175e-03f, 1.07060734e-03f,
        -1.00794900e-03f, -4.83929366e-03f, 8.84249050e-04f, 5.43716189e-04f,
        3.99729324e-04f, -2.04325560e-03f, -1.05936371e-08f, 5.26274881e-08f,
        6.41240234e-08f, -3.11999564e-08f, 9.93057402e-05f, 2.09930984e-09f,
        7.42738067e-08f, 3.08501491e-08f, -3.80946510e-08f, -1.96123111e-07f,
        5.98033889e-09f, -1.23753994e-08f, -1.02812638e-08f, -8.36367278e-08f,
        -1.41277596e-07f, 1.83205643e-07f
    },
    {
        6.23500964e-04f, -5.49096381e-04f, 1.35954193e-04f, -2.09791004e-04f,
        -1.43713087e-05f, 9.81354654e-01f, -2.08852324e-03f, 2.62869732e-03f,
        4.42743360e-04f, -3.80354817e-04f, -5.49053657e-04f, -3.55218508e-05f,
        -5.02589042e-04f, -3.41144805e-05f, -3.85453802e-08f, -1.44015813e-08f,
        4.75799045e-09f, -8.48941095e-09f, 1.25372357e-09f, 9.91570487e-05f,
        -6.89399542e-08f, 9.10984213e-08f, 1.37570808e-08f, -4.16439327e-09f,
        -1.69832521e-08f, -6.18740570e-09f, -1.89930986e-08f, 3.71753206e-09f,
        -2.40514936e-07f, -1.35268778e-07f
    },
    {
        7.31115579e-04f, 3.09266936e-04f, 2.82160239e-04f, -2.70556146e-03f,
        -1.79500331e-03f, 1.44997099e-03f, 9.67704475e-01f, 5.03953896e-04f,
        4.97844070e-04f, -2.39649526e-04f, -4.88136243e-03f, -2.90185190e-03f,
        1.98369054e-03f, -1.01761578e-03f, 2.83919608e-08f, -3.76694125e-08f,
        7.26835747e-09f, -8.76092372e-08f, -5.68372549e-08f, 4.93167143e-08f,
        9.87027088e-05f, 1.40506238e-08f, 2.25191918e-08f, 1.10759020e-08f,
        -1.64043584e-07f, -1.06132127e-07f, 6.91422457e-08f, -3.33271295e-08f,
        -7.74748941e-08f, 1.43127181e-07f
    },
    {
        -2.67534633e-04f, -5.45253242e-05f, 1.94027001e-04f, -4.02219407e-03f,
        -5.58007334e-04f, -2.61618895e-03f, 3.66743159e-04f, 9.61133361e-01f,
        -1.34751870e-04f, 3.50039889e-04f, 1.15975214e-03f, -2.30641337e-03f,
        7.05526769e-03f, 5.85047121e-04f, -1.31698981e-08f, 2.59071111e-08f,
        1.41203076e-08f, -1.21530917e-07f, -2.35926478e-08f, -8.42759604e-08f,
        9.44685041e-09f, 9.84728176e-05f, -1.83320337e-09f, 1.13447154e-08f,
        4.45348149e-08f, -8.99187569e-08f, 2.45045555e-07f, 1.15479226e-08f,
        3.57760754e-08f, -1.48736902e-07f
    },
    {
        -1.77075344e-04f, 9.34980380e-06f, -2.11170671e-04f, 2.54309300e-04f,
        2.12597544e-04f, -1.25924373e-04f, 9.34594776e-04f, 1.51943867e-04f,
        9.55101728e-01f, -2.21889830e-04f, -7.12945999e-04f, 3.34668020e-03f,
        1.09458098e-03f, 2.37590168e-04f, -6.20108986e-09f, -1.42792966e-09f,
        3.95317343e-08f, 2.31821073e-09f, 2.73498868e-09f, -5.26481747e-09f,
        3.71295101e-08f, 7.76497089e-09f, 9.83041682e-05f, -1.24428006e-08f,
        -2.51121897e-08f, 1.19105863e-07f, 3.42410829e-08f, 7.12331349e-09f,
        2.27044374e-08f, -2.10911910e-08f
    },
    {
        1.00195152e-03f, 8.87635339e-04f, 5.82270768e-05f, -1.75146898e-03f,
        5.19777229e-03f, -3.90316942e-04f, 1.19062010e-04f, 3.51527240e-04f,
        -8.31053840e-05f, 9.51835215e-01f, 2.04680907e-03f, 1.40749081e-03f,
        8.45561561e-04f, -7.34524429e-03f, 2.35080826e-08f, 1.24847297e-08f,
        -3.00873082e-09f, -4.07959853e-08f, 1.39891426e-07f, -4.54719773e-09f,
        2.29900792e-08f, 1.13855512e-08f, -7.78312259e-09f, 9.82158381e-05f,
        7.46829656e-08f, 5.13667402e-08f, 3.96672526e-08f, -2.82682862e-07f,
        -1.03812056e-07f, -1.72904578e-07f
    },
    {
        -4.95565764e-04f, 9.59415396e-04f, -2.65237788e-04f, 3.33005650e-04f,
        -8.41843212e-06f, -3.00135376e-04f, 4.59033391e-03f, -3.81381979e-04f,
        -3.42028128e-04f, -2.09814729e-03f, 9.36218500e-01f, -7.23350386e-05f,
        -1.13159150e-03f, 2.25709067e-04f, -8.37043945e-09f, 4.31649880e-08f,
        -6.62706690e-09f, 4.77598547e-08f, -2.36350406e-08f, -8.65026895e-09f,
        1.53497027e-07f, -7.19683646e-09f, -1.26776243e-08f, -6.44229416e-08f,
        9.76487427e-05f, -1.41928229e-08f, -4.28080291e-08f, 2.52238177e-08f,
        2.03315679e-07f, -1.61774352e-07f
    },
    {
        -7.60861658e-05f, 3.35646037e-04f, 1.61582866e-04f, 1.91262428e-04f,
        -5.18118668e-06f, -1.67769686e-04f, 2.46299966e-03f, 1.91037729e-03f,
        -1.97744137e-03f, -1.07609225e-03f, -6.71039335e-04f, 9.21912909e-01f,
        1.90297535e-04f, 3.79725476e-04f, -1.55956037e-09f, 1.39900749e-08f,
        1.00100035e-08f, -1.33939029e-08f, -3.03485201e-08f, -1.05496030e-08f,
        7.39805799e-08f, 5.17339913e-08f, -5.97917449e-08f, -3.20913429e-08f,
        -3.42874920e-08f, 9.71769987e-05f, 1.77634742e-08f, 2.35117543e-08f,
        3.72062203e-08f, -6.54117258e-08f
    },
    {
        -1.99061746e-04f, -5.02735929e-06f, 1.09674863e-03f, -2.26401593e-04f,
        -2.00955619e-04f, -3.96516174e-04f, -1.72080204e-03f, -6.79958099e-03f,
        -6.31101255e-04f, -1.30678806e-03f, -4.14675247e-04f, -5.35395753e-04f,
        9.17560697e-01f, 4.71804990e-04f, -3.96390343e-09f, 7.26533234e-09f,
        3.63675454e-08f, -5.88917715e-09f, -3.00340588e-08f, -1.54105226e-08f,
        -5.52102435e-08f, -2.20310270e-07f, -2.37143318e-08f, -3.27448468e-08f,
        -1.86634495e-08f, -6.67580613e-09f, 9.70101901e-05f, 1.56365783e-08f,
        6.52285195e-08f, -1.26434486e-07f
    },
    {
        5.11853905e-05f, 1.41211681e-03f, 5.22858638e-04f, -3.80355516e-04f,
        2.24992851e-04f, -8.19351117e-05f, 8.05830641e-05f, -3.66534659e-04f,
        -1.20518307e-04f, 6.24440005e-03f, -5.02740440e-05f, 7.87695826e-05f,
        -4.71598265e-04f, 8.88155937e-01f, -4.97898167e-09f, 3.72170241e-08f,
        1.47185579e-08f, -6.59490329e-09f, -7.13025505e-09f, 2.03127248e-09f,
        3.62199226e-09f, -2.03513402e-08f, -4.92073582e-09f, 1.75520171e-07f,
        1.57191113e-08f, 1.32685285e-08f, -1.61986673e-08f, 9.60739635e-05f,
        6.54500383e-08f, 5.05815265e-08f
    },
    {
        -5.47226667e+00f, -4.27835808e+01f, -9.17171955e+00f, 6.45615339e+00f,
        -1.24973965e+01f, 1.51890802e+01f, -1.56460066e+01f, 5.54004908e+00f,
        1.92454517e+00f, -2.03194141e+01f, -4.23777312e-01f, 1.08768511e+00f,
        3.55111146e+00f, -1.42561998e+01f, 9.97154653e-01f, -2.39522755e-03f,
        -5.08226862e-04f, 6.67817949e-04f, -8.03376664e-04f, -4.31182300e-04f,
        -7.04424689e-04f, 1.92023086e-04f, 9.10750678e-05f, -1.22617313e-03f,
        1.45543949e-04f, 7.51187326e-05f, 2.35453830e-04f, -8.67229654e-04f,
        1.44488167e-03f, 8.59460444e-04f
    },
    {
        2.81556644e+01f, -5.69915390e+01f, -4.58817863e+00f, 4.42810822e+01f,
        -5.15254059e+01f, 3.48926506e+01f, 2.76596928e+00f, -1.69502487e+01f,
        -5.97112298e-01f, -2.21034298e+01f, -2.96539116e+01f, -1.03775969e+01f,
        2.65714288e+00f, -4.29025764e+01f, 1.15057861e-03f, 9.94129717e-01f,
        8.82734603e-05f, 2.54530855e-03f, -3.04790470e-03f, 1.82647386e-03f,
        -8.27421900e-04f, -2.92906014e-04f, -6.56512639e-05f, -1.46182557e-03f,
        -1.27093389e-03f, -4.69216990e-04f, 2.88960757e-04f, -2.40022736e-03f,
        9.20881750e-04f, -2.24905508e-03f
    },
    {
        6.77602482e+00f, -6.85583735e+00f, -6.11557350e+01f, -4.15160904e+01f,
        -4.83901024e+01f, -3.63406706e+00f, 1.40971336e+01f, 1.17024517e+01f,
        -6.06719017e+00f, -1.05190506e+01f, 9.19883537e+00f, -9.01718438e-01f,
        -2.92239513e+01f, -1.70807285e+01f, 2.89294578e-04f, -2.55055638e-05f,
        9.92706656e-01f, -2.08235439e-03f, -2.60237581e-03f, -1.78031929e-04f,
        6.65467407e-04f, 7.43319106e-04f, 6.37286983e-04f, -6.30717201e-04f,
        5.11479389e-04f, 5.00548085e-05f, -1.49015791e-03f, -9.30348469e-04f,
        2.42510083e-04f, -5.14221436e-04f
    },
    {
        -1.36770809e+00f, -4.57757568e+01f, 3.49385605e+01f, -2.57929352e+02f,
        -3.09256363e+00f, -8.62656236e-02f, 5.12300339e+01f, 8.83542480e+01f,
        -2.05960255e+01f, 3.27785645e+01f, -2.45312095e+00f, 1.49113550e+01f,
        -1.99127979e+01f, 2.22872391e+01f, 2.73924845e-04f, -1.96784176e-03f,
        1.74656324e-03f, 9.82965887e-01f, -7.32591201e-04f, -3.20321196e-05f,
        2.63479911e-03f, 4.71008848e-03f, -1.16331631e-03f, 2.01288774e-03f,
        6.19263854e-04f, 3.54752032e-04f, -9.80156474e-04f, 1.26662396e-03f,
        2.81552947e-03f, -1.88665302e-03f
    },
    {
        -1.05506408e+00f, 4.53170090e+01f, 4.36086235e+01f, -1.37512779e+00f,
        -3.07901306e+02f, 2.44143903e-01f, 4.22309456e+01f, 2.12061920e+01f,
        -1.99227600e+01f, -9.56453629e+01f, 1.74657211e+01f, 1.07828331e+01f,
        8.00242424e+00f, -3.97269630e+01f, -2.28678124e-04f, 1.80917012e-03f,
        2.00894172e-03f, -6.44810381e-04f, 9.80992973e-01f, 4.57556562e-05f,
        2.18788534e-03f, 9.70935449e-04f, -1.09314267e-03f, -5.51408343e-03f,
        4.12694179e-04f, -6.52184099e-05f, -7.04185077e-05f, -2.33518891e-03f,
        -2.81546824e-03f, 3.65503831e-03f
    },
    {
        1.24131842e+01f, -1.09339952e+01f, 2.70503068e+00f, -4.19077444e+00f,
        -2.78575301e-01f, -3.71504852e+02f, -4.13855362e+01f, 5.20242233e+01f,
        8.75521278e+00f, -7.52921724e+00f, -1.07794743e+01f, -6.67414486e-01f,
        -9.80656528e+00f, -6.83402419e-01f, -5.59106935e-04f, -4.69853840e-04f,
        1.40300923e-04f, -2.39407629e-04f, 2.03854615e-05f, 9.76962686e-01f,
        -2.06823903e-03f, 2.68834317e-03f, 4.21206845e-04f, -2.09783160e-04f,
        -5.19704481e-04f, -1.34479575e-04f, -5.43434522e-04f, 6.23531014e-05f,
        -4.79157129e-03f, -2.69645592e-03f
    },
    {
        1.45399790e+01f, 6.12786770e+00f, 5.58594608e+00f, -5.36835136e+01f,
        -3.55856400e+01f, 2.87266312e+01f, -6.42095947e+02f, 9.86849689e+00f,
        9.84208107e+00f, -4.75981855e+00f, -9.59632187e+01f, -5.68677254e+01f,
        3.88924751e+01f, -1.98460884e+01f, 8.09073274e-04f, -6.44919055e-04f,
        2.38786582e-04f, -2.64696730e-03f, -1.72925380e-03f, 1.46456901e-03f,
        9.63368595e-01f, 4.46184800e-04f, 6.13647338e-04f, 1.39593642e-04f,
        -4.88200039e-03f, -3.07017588e-03f, 2.03167205e-03f, -9.98864882e-04f,
        -1.54497335e-03f, 2.84634787e-03f
    },
    {
        -5.31727028e+00f, -1.05181968e+00f, 3.84623981e+00f, -7.97011948e+01f,
        -1.10493412e+01f, -5.17880745e+01f, 7.18552685e+00f, -7.71928284e+02f,
        -2.65132642e+00f, 6.86209536e+00f, 2.27444477e+01f, -4.51372833e+01f,
        1.38051025e+02f, 1.14384327e+01f, -3.50973045e-04f, 4.96119261e-04f,
        3.45234585e-04f, -3.76004423e-03f, -6.55391952e-04f, -2.54876888e-03f,
        3.09402065e-04f, 9.56608415e-01f, -8.13302468e-05f, 3.41542473e-04f,
        1.26895821e-03f, -2.54936237e-03f, 7.20450096e-03f, 4.23403224e-04f,
        7.12950772e-04f, -2.95455917e-03f
    },
    {
        -3.51093578e+00f, 1.89148083e-01f, -4.18623352e+00f, 5.02313089e+00f,
        4.19205618e+00f, -2.48856640e+00f, 1.84405918e+01f, 2.98985195e+00f,
        -8.90617676e+02f, -4.35854006e+00f, -1.40083361e+01f, 6.54396133e+01f,
        2.14293957e+01f, 4.63679838e+00f, -1.82456773e-04f, -2.51842157e-05f,
        7.12592970e-04f, 1.30857909e-04f, 1.25005608e-04f, -1.46614912e-04f,
        1.04883790e-03f, 2.04542870e-04f, 9.51249540e-01f, -3.20590887e-04f,
        -7.35903450e-04f, 3.47390771e-03f, 1.04323670e-03f, 2.20259681e-04f,
        4.50541527e-04f, -4.18528041e-04f
    },
    {
        1.98605270e+01f, 1.76035023e+01f, 1.16745496e+00f, -3.46558952e+01f,
        1.02799950e+02f, -7.72194195e+00f, 2.36398244e+00f, 6.90942430e+00f,
        -1.64137185e+00f, -9.55207947e+02f, 4.01102142e+01f, 2.74964886e+01f,
        1.64912052e+01f, -1.42564911e+02f, 8.03179515e-04f, 5.46122610e-04f,
        -3.98630727e-05f, -1.39721402e-03f, 4.51816246e-03f, -2.21531562e-04f,
        4.95322340e-04f, 3.43191001e-04f, -1.82034608e-04f, 9.48402226e-01f,
        2.16102065e-03f, 1.48512784e-03f, 1.06625969e-03f, -8.03206395e-03f,
        -2.06054538e-03f, -3.42809223e-03f
    },
    {
        -9.78623104e+00f, 1.89487400e+01f, -5.23881245e+00f, 6.52023268e+00f,
        -2.11641997e-01f, -5.88056469e+00f, 9.02582855e+01f, -7.46489477e+00f,
        -6.69536686e+00f, -4.11283188e+01f, -1.26104993e+03f, -1.40320802e+00f,
        -2.20100479e+01f, 4.27085257e+00f, -3.32456373e-04f, 1.17606355e-03f,
        -2.20415182e-04f, 1.05508370e-03f, -4.70132363e-04f, -2.71480647e-04f,
        4.57552634e-03f, -2.69888376e-04f, -3.65005486e-04f, -1.97655777e-03f,
        9.31962132e-01f, -3.04452202e-04f, -1.22284156e-03f, 5.71881712e-04f,
        4.01983457e-03f, -3.19498638e-03f
    },
    {
        -1.49546957e+00f, 6.61207867e+00f, 3.18585181e+00f, 3.74052405e+00f,
        -1.11686483e-01f, -3.29097700e+00f, 4.82972832e+01f, 3.74386024e+01f,
        -3.87090950e+01f, -2.10313969e+01f, -1.30736094e+01f, -1.54005286e+03f,
        3.68280339e+00f, 7.27811193e+00f, -5.64003640e-05f, 3.89207562e-04f,
        2.51731835e-04f, -1.99475966e-04f, -5.99785300e-04f, -2.64432689e-04f,
        2.28818669e-03f, 1.66331080e-03f, -1.84421474e-03f, -9.94334812e-04f,
        -9.00571933e-04f, 9.17861879e-01f, 4.13446163e-04f, 5.89004019e-04f,
        7.33634224e-04f, -1.28896034e-03f
    },
    {
        -3.92158270e+00f, -1.07076012e-01f, 2.15893192e+01f, -4.34764528e+00f,
        -3.93115425e+00f, -7.73211670e+00f, -3.37462463e+01f, -1.33117813e+02f,
        -1.23268948e+01f, -2.55540905e+01f, -8.06363869e+00f, -1.04119415e+01f,
        -1.62465112e+03f, 9.13487053e+00f, -1.45387909e-04f, 1.41036071e-04f,
        1.08734774e-03f, -1.91552914e-04f, -6.58862700e-04f, -4.36830975e-04f,
        -1.66835368e-03f, -6.63120393e-03f, -6.79353427e-04f, -1.08552538e-03f,
        -5.06638200e-04f, -3.10881878e-04f, 9.13117468e-01f, 4.66026133e-04f,
        1.28562213e-03f, -2.48802989e-03f
    },
    {
        1.02984917e+00f, 2.76954117e+01f, 1.02428837e+01f, -7.46681881e+00f,
        4.50105190e+00f, -1.60260999e+00f, 1.57930028e+00f, -7.10316420e+00f,
        -2.34361005e+00f, 1.21504387e+02f, -1.02065814e+00f, 1.49252391e+00f,
        -9.10838604e+00f, -2.19306274e+03f, -8.00354464e-05f, 1.21068489e-03f,
        4.66493249e-04f, -2.58632819e-04f, -6.25214816e-05f, 1.20816958e-05f,
        9.85878651e-05f, -5.22423477e-04f, -1.37267270e-04f, 5.55699691e-03f,
        2.90215365e-04f, 2.86054186e-04f, -4.76115762e-04f, 8.84854674e-01f,
        1.28140626e-03f, 9.88257932e-04f
    }
};

/*
 * C: output matrix (design.json active.discrete_model.C), p x 2n, row-major;
 * y = C x + D u_prev in the sensors' units. Only the first 14 columns are stored: the rest are zero in every row.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_C[FQ_PAPER_THERMAL_30_F_NY][14u] = {
    {
        2.81266570e+00f, 4.26228714e+00f, 9.89800155e-01f, -1.40172970e+00f,
        3.02895689e+00f, -2.36886501e+00f, -2.69894648e+00f, 1.95104384e+00f,
        4.86297518e-01f, 6.11502886e-01f, -2.65532517e+00f, -1.25953293e+00f,
        -1.08623588e+00f, -3.06725097e+00f
    },
    {
        2.76319194e+00f, -2.69494438e+00f, -2.76279497e+00f, 1.55334663e+00f,
        2.35438323e+00f, -4.69167978e-01f, 1.28744006e+00f, 5.18469870e-01f,
        -2.79510236e+00f, 1.49017763e+00f, 9.38019037e-01f, -2.87432408e+00f,
        -1.29992616e+00f, -3.42661428e+00f
    }
};

/*
 * K: discrete LQR gain (design.json active.lqr.K), m x 2n, row-major; u = -K xh;
 * the update precomputes up = -K xp for the next output.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_K[FQ_PAPER_THERMAL_30_F_NU][FQ_PAPER_THERMAL_30_F_NX] = {
    {
        1.34664600e+03f, -1.92685327e+03f, 1.97659821e+02f, -1.17013965e+03f,
        -6.12132202e+02f, 1.46260483e+02f, 4.24757568e+02f, 3.19879547e+02f,
        -1.61801392e+02f, 1.17008118e+02f, -7.24308411e+02f, -1.14233582e+02f,
        1.23751428e+03f, -1.29569495e+03f, 1.24134183e+00f, 9.41455662e-01f,
        4.48597297e-02f, 1.86684167e+00f, -1.79748857e+00f, -1.77324879e+00f,
        -1.12871754e+00f, 4.57612455e-01f, 7.72193611e-01f, -4.22508866e-01f,
        1.95215333e+00f, 1.01890504e+00f, 7.08371460e-01f, 1.60883927e+00f
    },
    {
        -1.20196228e+03f, -2.65764282e+03f, -7.33721680e+02f, -4.62589447e+02f,
        2.46020679e+03f, -7.84831970e+02f, 5.06071228e+02f, -1.26860059e+03f,
        -5.40843811e+02f, -2.40455713e+03f, -2.40940112e+03f, -4.77877563e+02f,
        -3.11774707e+03f, 4.70316498e+02f, 9.77859879e+00f, -1.42579069e+01f,
        -1.99327791e+00f, -3.69867516e+00f, 5.79122066e+00f, -3.37193203e+00f,
        2.80331063e+00f, -2.50387669e+00f, -4.72236812e-01f, -3.66729355e+00f,
        -2.09588218e+00f, -1.61462784e+00f, -1.76047826e+00f, 1.57624936e+00f
    }
};

/*
 * MT: transpose of the Kalman current-estimator (filter) gain M (design.json
 * active.observer.M, 2n x p), p x 2n, row-major (row i is column i of M);
 * xh = xp + M (y - y_offset - C xp - D u_prev).
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_MT[FQ_PAPER_THERMAL_30_F_NY][FQ_PAPER_THERMAL_30_F_NX] = {
    {
        2.56985515e-01f, 1.43269941e-01f, 1.43528774e-01f, 4.31155860e-02f,
        3.37766930e-02f, 7.23211765e-02f, 5.54119349e-02f, -7.61521310e-02f,
        -3.13306302e-02f, -4.26218882e-02f, 7.12532103e-02f, -2.17915676e-03f,
        4.63318489e-02f, 2.34787893e-02f, 1.37601608e+02f, 3.05065491e+02f,
        -7.43310013e+01f, -1.85752075e+02f, 2.21505951e+02f, -1.90445068e+02f,
        -1.74523041e+02f, 1.27725319e+02f, 8.00533473e-01f, 1.37899734e+02f,
        -3.38721123e+01f, -1.07428154e+02f, 2.47396755e+00f, -1.35564852e+01f
    },
    {
        1.92108855e-01f, -1.31785989e-01f, 3.13838199e-02f, -4.32999525e-03f,
        -9.14083049e-03f, 5.03118092e-04f, 1.14400107e-02f, 3.56796235e-02f,
        9.64809395e-03f, 8.01226473e-04f, -2.91920416e-02f, 1.61812939e-02f,
        -1.16807092e-02f, 2.35606153e-02f, 1.94101624e+02f, -7.09681244e+01f,
        -9.38736801e+01f, 1.63708313e+02f, 1.05783356e+02f, 6.27407837e+01f,
        1.03258919e+02f, 1.01296301e+01f, -1.52046066e+02f, 1.23781776e+02f,
        3.70242805e+01f, -1.50367416e+02f, -1.09302238e+02f, -1.05881256e+02f
    }
};

/*
 * KM: K M (the LQR gain times the estimator gain, computed in double from the stored
 * K and M), m x p, row-major; the output's command u = sat(up - KM r) = sat(-K xh).
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_KM[FQ_PAPER_THERMAL_30_F_NU][FQ_PAPER_THERMAL_30_F_NY] = {
    {
        6.22568893e+01f, 8.25040741e+01f
    },
    {
        -2.18883936e+03f, 3.10415527e+03f
    }
};

/*
 * y_offset: sensor readings at the linearisation point (design.json
 * active.observer.y_offset, zeros when absent), p; subtracted from every reading.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_y_offset[FQ_PAPER_THERMAL_30_F_NY] = {
    -5.07306424e-04f, -2.13115680e-04f
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range);
 * a reading is valid when finite and within +-y_range.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_y_range[FQ_PAPER_THERMAL_30_F_NY] = {
    9.99999978e-03f, 9.99999978e-03f
};

/*
 * V_max: full-scale patch voltage, volts per unit command (design.json active.V_max), m.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_V_max[FQ_PAPER_THERMAL_30_F_NU] = {
    2.50000000e+02f, 2.50000000e+02f
};

/* u_max: command limit, |u| <= u_max (design.json active.u_max). */
static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_u_max = 1.00000000e+00f;

FQ_PAPER_THERMAL_30_F_CODE_SECTION void fq_paper_thermal_30_f_init(fq_paper_thermal_30_f_state *s)
{
    fq_paper_thermal_30_f_reset(s);
}

/* zero estimate and held command, so yp = C 0 + D 0 = 0 and up = -K 0 = 0 (the faults and counters are kept) */
static void fq_paper_thermal_30_f_zero_estimate(fq_paper_thermal_30_f_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_THERMAL_30_F_NX + FQ_PAPER_THERMAL_30_F_NU); j++) {
        s->z[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NX; j++) {
        s->xp[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NU; j++) {
        s->u_prev[j] = 0.00000000e+00f;
        s->up[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NY; j++) {
        s->yp[j] = 0.00000000e+00f;
        s->r[j] = 0.00000000e+00f;
    }
}

FQ_PAPER_THERMAL_30_F_CODE_SECTION void fq_paper_thermal_30_f_reset(fq_paper_thermal_30_f_state *s)
{
    uint32_t i;
    fq_paper_thermal_30_f_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings: .invalid, the run counters and the sensor fault bits */
static unsigned int fq_paper_thermal_30_f_check_inputs(fq_paper_thermal_30_f_state *s, const fq_paper_thermal_30_f_inputs *in, fq_paper_thermal_30_f_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
        if (fq_inrange_f(in->y[i], fq_paper_thermal_30_f_y_range[i]) == 0u) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_THERMAL_30_F_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_THERMAL_30_F_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_THERMAL_30_F_RAMFUNC void fq_paper_thermal_30_f_output(fq_paper_thermal_30_f_state *s, const fq_paper_thermal_30_f_inputs *in, fq_paper_thermal_30_f_outputs *out)
{
    unsigned int w = fq_paper_thermal_30_f_check_inputs(s, in, out);
    unsigned int finite = 1u;
    uint32_t i;
    fq_paper_thermal_30_f_real *z = s->z;           /* [xh; u]: the command here, the corrected estimate in the update */

    if ((w == 0u) && (out->invalid == 0u)) {
        /* innovation: r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
            s->r[i] = (in->y[i] - fq_paper_thermal_30_f_y_offset[i]) - s->yp[i];
        }
    } else {
        /* the sample is dropped: r = 0, a prediction-only step */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
            s->r[i] = 0.00000000e+00f;
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (r = 0: u = sat(up) exactly); a non-finite v fails both comparisons of fq_inrange */
    for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NU; i++) {
        const fq_paper_thermal_30_f_real v = s->up[i] - fq_dot_f(fq_paper_thermal_30_f_KM[i], s->r, FQ_PAPER_THERMAL_30_F_NY);
        if (fq_isfinite_f(v) == 0u) {
            finite = 0u;
        } else if (fq_inrange_f(v, fq_paper_thermal_30_f_u_max) == 0u) {
            w |= FQ_PAPER_THERMAL_30_F_STATUS_CMD_SAT;
        } else {
            /* inside the limit */
        }
        z[FQ_PAPER_THERMAL_30_F_NX + i] = fq_sat_f(v, fq_paper_thermal_30_f_u_max);
    }
    if (finite == 0u) {
        w |= FQ_PAPER_THERMAL_30_F_FAULT_NONFINITE;
    }
    if ((w & FQ_PAPER_THERMAL_30_F_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_thermal_30_f_zero_estimate(s);
    }
    for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NU; i++) {
        out->u[i] = z[FQ_PAPER_THERMAL_30_F_NX + i];
        out->volts[i] = z[FQ_PAPER_THERMAL_30_F_NX + i] * fq_paper_thermal_30_f_V_max[i];
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_30_F_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_THERMAL_30_F_RAMFUNC void fq_paper_thermal_30_f_update(fq_paper_thermal_30_f_state *s, const fq_paper_thermal_30_f_inputs *in, fq_paper_thermal_30_f_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_THERMAL_30_F_FAULT_HALT) == 0u) {
        unsigned int finite = 1u;
        uint32_t i;
        uint32_t j;
        fq_paper_thermal_30_f_real *z = s->z;       /* [xh; u] */
        /* correct: xh = xp + M r (M^T row by row; r = 0 for a dropped sample) */
        for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NX; j++) {
            z[j] = s->xp[j];
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
            const fq_paper_thermal_30_f_real ri = s->r[i];
            for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NX; j++) {
                z[j] += fq_paper_thermal_30_f_MT[i][j] * ri;
            }
        }
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NX; j++) {
            s->xp[j] = fq_dot_f(fq_paper_thermal_30_f_AB[j], s->z, FQ_PAPER_THERMAL_30_F_NX + FQ_PAPER_THERMAL_30_F_NU);
            finite &= fq_isfinite_f(s->xp[j]);
        }
        for (j = 0u; j < FQ_PAPER_THERMAL_30_F_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_THERMAL_30_F_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NY; i++) {
            s->yp[i] = fq_dot_f(fq_paper_thermal_30_f_C[i], s->xp, 14u);
            finite &= fq_isfinite_f(s->yp[i]);
        }
        for (i = 0u; i < FQ_PAPER_THERMAL_30_F_NU; i++) {
            s->up[i] = -fq_dot_f(fq_paper_thermal_30_f_K[i], s->xp, FQ_PAPER_THERMAL_30_F_NX);
            finite &= fq_isfinite_f(s->up[i]);
        }
        if (finite == 0u) {
            /* the command already went out; the next sample starts from a zero estimate */
            fq_paper_thermal_30_f_zero_estimate(s);
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_THERMAL_30_F_FAULT_NONFINITE);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_THERMAL_30_F_FAULT_NONFINITE);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_THERMAL_30_F_RAMFUNC void fq_paper_thermal_30_f_step(fq_paper_thermal_30_f_state *s, const fq_paper_thermal_30_f_inputs *in, fq_paper_thermal_30_f_outputs *out)
{
    fq_paper_thermal_30_f_output(s, in, out);
    fq_paper_thermal_30_f_update(s, in, out);
}
