/*
 * controller.c - active flutter suppression: discrete LQR on the Kalman current estimate.
 *
 * case:              paper-dual
 * design.json:       sha256 3a91275c08a229411743238de5a1f30c2c6632f2ce6d3b512488b00969aa6eeb
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_dual_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_dual_f`.
 *
 * Multiply-adds per step: 984 (4 in fq_paper_dual_f_output: the command up - KM r;
 * 980 in fq_paper_dual_f_update: correction, prediction and the precomputed yp = C xp + D u,
 * up = -K xp); structural zeros of the tables are skipped at generation time. See
 * fq_paper_dual_f_controller.h for the algorithm and the API.
 */
#include "fq_paper_dual_f_controller.h"
#include "fq_util.h"

const char fq_paper_dual_f_design_sha256[65] = "3a91275c08a229411743238de5a1f30c2c6632f2ce6d3b512488b00969aa6eeb";
const char fq_paper_dual_f_generator_version[27] = "flutterquell codegen 0.1.0";

/*
 * AB: the prediction matrices side by side, [Ad | Bd], 2n x (2n+m), row-major:
 * Ad discrete state matrix (design.json active.discrete_model.A, 2n x 2n) and Bd input
 * matrix (design.json active.discrete_model.B, 2n x m); ZOH at the sample period;
 * state [q, dq/dt] modal, mass-normalised; input u = V / V_max per patch.
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_AB[FQ_PAPER_DUAL_F_NX][FQ_PAPER_DUAL_F_NX + FQ_PAPER_DUAL_F_NU] = {
    {
        9.99291718e-01f, 2.69768178e-03f, -1.07851333e-03f, -7.83788098e-04f,
        5.18151326e-04f, -1.40487522e-04f, -8.45058297e-04f, 7.22767654e-05f,
        1.79693499e-03f, 3.12151213e-04f, -2.09461825e-04f, -3.27331654e-04f,
        -1.10420544e-04f, 2.31893922e-04f, 9.98140458e-05f, 5.11072287e-08f,
        -4.10744079e-08f, -7.07730319e-09f, -7.14561688e-10f, -6.68851641e-08f,
        -2.53892125e-08f, -1.73738424e-09f, 6.20529406e-08f, 1.78186390e-08f,
        6.24844221e-09f, 5.11389997e-09f, 3.13164661e-10f, 2.73974998e-09f,
        4.95238197e-08f, 3.46401308e-08f
    },
    {
        -2.69779586e-03f, 9.95781660e-01f, -2.41345464e-04f, -3.10287508e-03f,
        4.00924217e-03f, -1.86050811e-03f, -6.01112377e-04f, 1.13084912e-03f,
        1.31840305e-03f, 3.69410118e-04f, 1.52560242e-03f, -1.52374880e-04f,
        1.00284851e-04f, 2.85907136e-03f, -1.28651493e-07f, 9.96710005e-05f,
        -1.50088155e-08f, -5.05763857e-08f, 1.06660437e-07f, -6.34103756e-08f,
        6.27316465e-09f, 5.53210029e-08f, 1.01108437e-08f, 3.37332332e-12f,
        7.29000078e-08f, 2.65704347e-09f, -7.27805860e-09f, 1.08921299e-07f,
        -1.42804524e-08f, -1.27831214e-07f
    },
    {
        1.07767782e-03f, 2.46857147e-04f, 9.94442701e-01f, -2.37843278e-03f,
        -3.66120506e-03f, -6.94684451e-04f, -6.90697168e-04f, -5.72771009e-04f,
        -7.53784319e-04f, -2.28100544e-04f, 2.99919338e-04f, -8.22422327e-04f,
        -1.85074005e-03f, -1.76480785e-03f, 3.07866728e-08f, 1.25176758e-09f,
        9.95699593e-05f, -4.87167959e-08f, -1.02270434e-07f, -3.50307552e-08f,
        -4.98270758e-08f, -4.00777260e-08f, 2.96115732e-09f, -5.37906075e-08f,
        1.00079527e-08f, -3.47024738e-08f, -7.45860902e-08f, -5.23131547e-08f,
        2.18949747e-09f, -2.90847080e-08f
    },
    {
        7.81148381e-04f, 3.10229906e-03f, 2.37388723e-03f, 9.85798061e-01f,
        -3.39119521e-04f, 3.75853298e-04f, 5.49982954e-03f, -4.90270136e-03f,
        5.13422056e-05f, 4.78431641e-04f, -1.17549824e-03f, 1.09896145e-03f,
        7.49773870e-04f, -1.67203671e-03f, 4.50209718e-08f, 1.56247665e-07f,
        1.09686894e-07f, 9.92892383e-05f, -2.51075907e-08f, -1.15483338e-08f,
        1.43686904e-07f, -1.58361132e-07f, 2.55427834e-09f, 1.50512651e-08f,
        -2.59159485e-08f, 5.10352365e-08f, 5.24840660e-09f, -4.54500260e-08f,
        1.37669304e-07f, -1.07148921e-07f
    },
    {
        -5.15216379e-04f, -4.00900748e-03f, 3.66198295e-03f, 3.45399836e-04f,
        9.82166290e-01f, 3.48618050e-04f, 1.87939475e-03f, 2.44685612e-03f,
        7.25254463e-03f, 3.20585887e-03f, 5.48828626e-04f, -1.86093064e-04f,
        -8.58116895e-04f, 2.26551387e-03f, -3.50812854e-08f, -1.60746509e-07f,
        1.41956662e-07f, -2.27290542e-09f, 9.91853085e-05f, 7.65120856e-09f,
        5.64006690e-08f, 5.32275486e-08f, 2.09839882e-07f, 1.00480428e-07f,
        -1.56864868e-08f, -1.19970567e-08f, -6.95161688e-08f, 4.96370163e-08f,
        -1.33747562e-07f, 7.09641554e-08f
    },
    {
        1.47399056e-04f, 1.86014583e-03f, 6.94972812e-04f, -3.79339996e-04f,
        -3.47492314e-04f, 9.77473259e-01f, -6.57682598e-04f, -4.69060661e-03f,
        1.94366311e-03f, 2.05057906e-04f, 5.10090686e-05f, 1.00909104e-03f,
        -4.74086810e-05f, 2.34054154e-04f, -5.69863339e-08f, 6.06975732e-08f,
        1.13994574e-08f, -3.66853463e-08f, -1.56015005e-08f, 9.89786058e-05f,
        -1.33881439e-08f, -1.31318899e-07f, 7.77429818e-08f, -4.94849584e-09f,
        -4.88601115e-09f, 5.07317139e-08f, -9.23760446e-09f, 4.38478898e-09f,
        -1.94214493e-07f, -8.58255760e-08f
    },
    {
        8.43239308e-04f, 5.99970052e-04f, 6.93109003e-04f, -5.49352728e-03f,
        -1.87195814e-03f, 6.50626898e-04f, 9.66296554e-01f, -4.80670424e-04f,
        -1.34325965e-05f, -4.81341383e-04f, -8.10149033e-03f, 2.52661132e-03f,
        1.27047626e-03f, -6.67552755e-04f, 3.09273283e-08f, 4.61471323e-08f,
        -3.49063112e-09f, -2.23466500e-07f, -6.88779380e-08f, 3.03469783e-08f,
        9.86271116e-05f, -1.33716433e-08f, -2.06164579e-08f, -3.69260711e-08f,
        -2.46426822e-07f, 8.48664214e-08f, 4.04388310e-08f, -2.34064892e-08f,
        -2.64650062e-08f, -3.01743484e-08f
    },
    {
        -6.80359954e-05f, -1.12725236e-03f, 5.74795704e-04f, 4.90398332e-03f,
        -2.44590384e-03f, 4.68341308e-03f, 4.95420070e-04f, 9.58521366e-01f,
        5.46247058e-04f, 1.08544482e-03f, -3.95529409e-04f, -7.94766843e-03f,
        -6.92755636e-03f, 1.87878357e-03f, -6.42365627e-09f, -2.02113632e-08f,
        -1.55616786e-09f, 1.69420275e-07f, -1.10197810e-07f, 1.82073805e-07f,
        1.92510754e-08f, 9.83443897e-05f, 3.33630759e-08f, 3.05179668e-08f,
        -1.92746406e-08f, -2.26066007e-07f, -2.36205508e-07f, 5.26196722e-08f,
        6.38379216e-09f, -9.56098418e-08f
    },
    {
        -1.79566990e-03f, -1.30838109e-03f, 7.41471245e-04f, -4.72148604e-05f,
        -7.24678766e-03f, -1.95216213e-03f, 1.58377170e-05f, -5.62881352e-04f,
        9.50316548e-01f, -3.09840061e-06f, -2.47819605e-03f, 2.24880845e-04f,
        1.21824350e-03f, 1.04891043e-02f, -5.80110076e-08f, -7.72984095e-08f,
        5.26516004e-08f, -7.19807269e-10f, -2.75106288e-07f, -5.26991784e-08f,
        -1.95861087e-08f, -3.82896737e-09f, 9.81087214e-05f, -5.74949732e-09f,
        -8.16142816e-08f, 1.36912828e-08f, 5.17850793e-08f, 3.22436705e-07f,
        4.42622206e-09f, 5.09528135e-08f
    },
    {
        -3.14553152e-04f, -3.63519124e-04f, 2.42139489e-04f, -4.78514878e-04f,
        -3.20498692e-03f, -2.02060066e-04f, 4.87812824e-04f, -1.09085918e-03f,
        -1.30066455e-05f, 9.45483565e-01f, -1.41987903e-03f, 1.87687378e-03f,
        -3.93356103e-03f, 3.58891720e-03f, -3.22024762e-09f, -2.43447555e-08f,
        -3.75673821e-08f, -1.69237300e-08f, -1.13988570e-07f, -1.84791702e-08f,
        -4.35705605e-09f, -4.23941025e-08f, -6.06615425e-09f, 9.79338365e-05f,
        -5.09697031e-08f, 4.31211937e-08f, -1.13490877e-07f, 1.01612365e-07f,
        3.10893959e-08f, 1.16996361e-07f
    },
    {
        2.04213531e-04f, -1.53558189e-03f, -2.95813865e-04f, 1.15687225e-03f,
        -5.43933362e-04f, -4.62082498e-05f, 8.08744598e-03f, 3.90460453e-04f,
        2.46735546e-03f, 1.41733151e-03f, 9.29110289e-01f, 2.51997670e-04f,
        -9.24812572e-04f, 1.68090465e-03f, 1.98983567e-08f, -2.98659835e-08f,
        -9.96394345e-09f, 5.19799386e-08f, -5.19096197e-08f, -8.07183387e-09f,
        2.96357427e-07f, 7.12205983e-09f, 8.43858032e-08f, 4.43009682e-08f,
        9.73697606e-05f, 2.86549784e-09f, -3.77487659e-08f, 7.56624345e-08f,
        2.20708117e-07f, -1.78594291e-07f
    },
    {
        3.17688507e-04f, 1.45101367e-04f, 8.26448028e-04f, -1.09126559e-03f,
        1.89184793e-04f, -1.00884307e-03f, -2.52904696e-03f, 7.92100094e-03f,
        -2.25878117e-04f, -1.85268873e-03f, -2.36869964e-04f, 9.19445157e-01f,
        1.13814475e-03f, -1.10005937e-03f, 2.64259334e-08f, 1.25035253e-08f,
        2.06449418e-08f, -2.25561934e-08f, 6.45185960e-10f, -1.71248171e-08f,
        -8.48110702e-08f, 3.06418315e-07f, -1.45346934e-09f, -8.21195201e-08f,
        -1.35909453e-08f, 9.70345282e-05f, 1.63137859e-08f, -4.64940371e-08f,
        1.08621322e-07f, -3.71151927e-08f
    },
    {
        1.08343542e-04f, -9.72852795e-05f, 1.85996795e-03f, -7.23937468e-04f,
        8.79063387e-04f, 6.39618884e-05f, -1.26534328e-03f, 6.92870468e-03f,
        -1.22440688e-03f, 3.92014673e-03f, 9.35367250e-04f, -1.13230373e-03f,
        9.10340130e-01f, -1.03359378e-03f, 7.55769758e-09f, -1.36909222e-08f,
        4.99800095e-08f, -4.38249685e-08f, -1.06021067e-08f, -5.37954659e-09f,
        -4.47214497e-08f, 2.29393919e-07f, -3.04757570e-08f, 1.50486997e-07f,
        2.48909160e-08f, -6.01133863e-08f, 9.67313026e-05f, -2.32362041e-08f,
        -3.04647045e-08f, 1.19240312e-07f
    },
    {
        -2.17318433e-04f, -2.85945344e-03f, 1.75606273e-03f, 1.65955082e-03f,
        -2.21737102e-03f, -2.24576070e-04f, 6.64020597e-04f, -1.86473620e-03f,
        -1.04665570e-02f, -3.57077806e-03f, -1.69757253e-03f, 1.11585821e-03f,
        1.02508487e-03f, 8.83297801e-01f, -1.21917747e-08f, -8.33984259e-08f,
        6.57435066e-08f, 6.62412560e-08f, -1.00373711e-07f, -1.09802318e-08f,
        2.14440696e-08f, -7.32496019e-08f, -3.83059017e-07f, -1.39388604e-07f,
        -3.84994472e-08f, 2.83867170e-08f, 4.62338257e-08f, 9.58456803e-05f,
        5.38633138e-08f, -2.41736359e-07f
    },
    {
        -1.41941862e+01f, 5.38633232e+01f, -2.15365391e+01f, -1.56404924e+01f,
        1.03430290e+01f, -2.72743917e+00f, -1.68024311e+01f, 1.47993159e+00f,
        3.56096382e+01f, 6.15740347e+00f, -4.18606806e+00f, -6.54585218e+00f,
        -2.19222116e+00f, 4.68450260e+00f, 9.96046662e-01f, 1.91907340e-03f,
        -1.17931678e-03f, -4.01838595e-04f, 1.57875824e-04f, -1.38093671e-03f,
        -7.87348195e-04f, -9.90974786e-06f, 1.83367997e-03f, 4.58857132e-04f,
        5.48171447e-05f, -7.32364106e-06f, -3.02919580e-05f, 1.32597546e-04f,
        9.90575762e-04f, 6.92651141e-04f
    },
    {
        -5.38951111e+01f, -8.44153366e+01f, -4.75851202e+00f, -6.18077202e+01f,
        7.98175583e+01f, -3.69977570e+01f, -1.19344511e+01f, 2.24508114e+01f,
        2.61850929e+01f, 7.36052704e+00f, 2.99922543e+01f, -3.08087897e+00f,
        1.99617410e+00f, 5.59444084e+01f, -3.46834026e-03f, 9.92018580e-01f,
        -3.79003875e-04f, -2.04232614e-03f, 3.46246781e-03f, -1.88275264e-03f,
        -7.41757394e-05f, 1.47847843e-03f, 6.39125297e-04f, 1.22872036e-04f,
        1.95641164e-03f, 1.19433605e-06f, -1.11892055e-04f, 3.11117293e-03f,
        -2.84960814e-04f, -2.55559362e-03f
    },
    {
        2.15119915e+01f, 4.97368479e+00f, -1.11044319e+02f, -4.73989792e+01f,
        -7.28569870e+01f, -1.38184404e+01f, -1.36869078e+01f, -1.13378868e+01f,
        -1.50282192e+01f, -4.38250351e+00f, 5.96255493e+00f, -1.61536427e+01f,
        -3.62820969e+01f, -3.46108589e+01f, 9.74187627e-04f, 1.07731001e-04f,
        9.89556968e-01f, -1.76398444e-03f, -3.25848022e-03f, -9.29936999e-04f,
        -1.22240721e-03f, -9.88954678e-04f, -1.92059277e-04f, -1.14604109e-03f,
        2.99671170e-04f, -9.62820544e-04f, -2.09556194e-03f, -1.62404345e-03f,
        4.48748360e-05f, -5.80096443e-04f
    },
    {
        1.55606470e+01f, 6.18579216e+01f, 4.72569084e+01f, -2.83394684e+02f,
        -6.68471384e+00f, 7.39713240e+00f, 1.09043343e+02f, -9.70215607e+01f,
        1.04759932e+00f, 9.43493176e+00f, -2.33120289e+01f, 2.16851082e+01f,
        1.49551535e+01f, -3.27780838e+01f, 1.15771778e-03f, 4.15020157e-03f,
        2.97713373e-03f, 9.81075585e-01f, -6.12207281e-04f, -1.06147047e-04f,
        4.69290745e-03f, -4.78307903e-03f, 6.78308352e-05f, 4.57572343e-04f,
        -9.06846311e-04f, 1.38004473e-03f, 3.55372758e-04f, -1.45683647e-03f,
        2.74407957e-03f, -2.13526003e-03f
    },
    {
        -1.02490168e+01f, -7.98725433e+01f, 7.29258118e+01f, 6.90319014e+00f,
        -3.55700562e+02f, 6.93279982e+00f, 3.72709312e+01f, 4.83755455e+01f,
        1.43315872e+02f, 6.32640381e+01f, 1.08109722e+01f, -3.63042879e+00f,
        -1.66602173e+01f, 4.46670570e+01f, -8.70257965e-04f, -4.54250537e-03f,
        4.05066228e-03f, 7.00809906e-05f, 9.77791607e-01f, 2.69167591e-04f,
        1.74772879e-03f, 1.87288143e-03f, 6.58907555e-03f, 3.06375744e-03f,
        -1.29912951e-04f, -2.99877924e-04f, -1.66377472e-03f, 1.73922756e-03f,
        -2.66445382e-03f, 1.41492626e-03f
    },
    {
        2.90778708e+00f, 3.69951782e+01f, 1.38160172e+01f, -7.59538364e+00f,
        -6.89040565e+00f, -4.48527771e+02f, -1.30767431e+01f, -9.27435608e+01f,
        3.82970428e+01f, 4.05392742e+00f, 1.04602683e+00f, 1.98264313e+01f,
        -7.72418857e-01f, 4.65739584e+00f, -1.08489546e-03f, 1.82956120e-03f,
        4.59627889e-04f, -8.56808852e-04f, -4.26231622e-04f, 9.72116649e-01f,
        -4.86381323e-04f, -4.17374494e-03f, 2.19157827e-03f, -3.02035187e-05f,
        -7.94579973e-05f, 1.34246750e-03f, -1.97119574e-04f, 1.65681718e-04f,
        -3.86612490e-03f, -1.70780462e-03f
    },
    {
        1.67329941e+01f, 1.19323940e+01f, 1.37077808e+01f, -1.08927864e+02f,
        -3.70069313e+01f, 1.28371220e+01f, -6.70073547e+02f, -9.31556034e+00f,
        -2.79194087e-01f, -9.45740700e+00f, -1.59101761e+02f, 4.94790955e+01f,
        2.49099350e+01f, -1.30444956e+01f, 8.96161306e-04f, 1.11629488e-03f,
        1.61600707e-04f, -6.27733627e-03f, -1.99230574e-03f, 8.20148154e-04f,
        9.61395442e-01f, -4.22898709e-04f, -4.13498667e-04f, -8.92949174e-04f,
        -7.58654065e-03f, 2.52292166e-03f, 1.22528581e-03f, -6.86247309e-04f,
        -5.33466111e-04f, -5.93326346e-04f
    },
    {
        -1.33753860e+00f, -2.22504845e+01f, 1.13686876e+01f, 9.71036453e+01f,
        -4.84485779e+01f, 9.25592346e+01f, 9.91585922e+00f, -8.23608704e+02f,
        1.06221666e+01f, 2.12625809e+01f, -7.80574465e+00f, -1.55650574e+02f,
        -1.35317657e+02f, 3.66434898e+01f, -1.51095606e-04f, -7.77050154e-04f,
        1.62415497e-04f, 5.00451867e-03f, -3.00533487e-03f, 5.17809996e-03f,
        5.48608950e-04f, 9.53185976e-01f, 8.42099718e-04f, 9.66046588e-04f,
        -5.13592677e-04f, -7.12558953e-03f, -6.98205316e-03f, 1.66681607e-03f,
        1.25031234e-04f, -1.90341834e-03f
    },
    {
        -3.55545616e+01f, -2.59038506e+01f, 1.46464653e+01f, -8.81155968e-01f,
        -1.43239761e+02f, -3.85690002e+01f, 2.61630386e-01f, -1.11888971e+01f,
        -9.85200562e+02f, -2.50911653e-01f, -4.85830002e+01f, 4.39281368e+00f,
        2.37672844e+01f, 2.03772308e+02f, -1.75245025e-03f, -1.96995190e-03f,
        1.29132962e-03f, -2.90061416e-05f, -7.88315851e-03f, -1.69875193e-03f,
        -3.83478298e-04f, -2.65743496e-04f, 9.45771039e-01f, -1.17762902e-04f,
        -2.44195317e-03f, 3.45245295e-04f, 1.43175723e-03f, 9.86316521e-03f,
        9.21892934e-05f, 1.00274652e-03f
    },
    {
        -6.22224569e+00f, -7.17034864e+00f, 4.76147938e+00f, -9.44741535e+00f,
        -6.32749329e+01f, -3.99301028e+00f, 9.59044170e+00f, -2.15097218e+01f,
        -4.41851020e-01f, -1.07956152e+03f, -2.77921848e+01f, 3.68129959e+01f,
        -7.67233582e+01f, 6.97280426e+01f, -1.69414823e-04f, -6.03461638e-04f,
        -6.61976053e-04f, -4.95357672e-04f, -3.33248032e-03f, -4.33254492e-04f,
        7.74817745e-05f, -1.20454456e-03f, -1.26910265e-04f, 9.40699577e-01f,
        -1.48185145e-03f, 1.48128602e-03f, -3.55505641e-03f, 3.20270332e-03f,
        6.17491431e-04f, 2.31326418e-03f
    },
    {
        4.05147362e+00f, -3.02828598e+01f, -5.80491543e+00f, 2.26377640e+01f,
        -1.08304100e+01f, -8.87358785e-01f, 1.58714401e+02f, 7.57644224e+00f,
        4.81849823e+01f, 2.76638470e+01f, -1.39985864e+03f, 5.03312540e+00f,
        -1.78919029e+01f, 3.24199486e+01f, 4.62405034e-04f, -1.10730913e-03f,
        -2.96733779e-04f, 1.41273567e-03f, -1.20968011e-03f, -1.74332075e-04f,
        8.56761821e-03f, 2.70983233e-04f, 2.49142293e-03f, 1.34824880e-03f,
        9.24075842e-01f, 1.42739053e-04f, -1.05197961e-03f, 2.05002865e-03f,
        4.35882341e-03f, -3.52832116e-03f
    },
    {
        6.25163937e+00f, 2.82672310e+00f, 1.62716579e+01f, -2.12904854e+01f,
        3.70564699e+00f, -1.96978855e+01f, -4.95759697e+01f, 1.54938538e+02f,
        -4.37553787e+00f, -3.60333977e+01f, -4.49750090e+00f, -1.58793433e+03f,
        2.20139503e+01f, -2.11292057e+01f, 6.27928355e-04f, 2.95079575e-04f,
        6.86203304e-04f, -8.10508966e-04f, 7.58884416e-05f, -6.75947580e-04f,
        -2.52326811e-03f, 8.70142877e-03f, -1.03366656e-04f, -2.23827548e-03f,
        -3.45995009e-04f, 9.14231956e-01f, 7.01521698e-04f, -1.28095550e-03f,
        2.14052666e-03f, -7.33030669e-04f
    },
    {
        2.13272023e+00f, -1.94751573e+00f, 3.65617714e+01f, -1.40637007e+01f,
        1.72028980e+01f, 1.37938762e+00f, -2.47187824e+01f, 1.35333115e+02f,
        -2.38735447e+01f, 7.63847427e+01f, 1.82348423e+01f, -2.20292568e+01f,
        -1.76455115e+03f, -1.99433327e+01f, 1.85341327e-04f, -3.02737550e-04f,
        1.61236350e-03f, -1.10462110e-03f, 8.84391411e-05f, -8.21841022e-05f,
        -1.30660029e-03f, 6.84797112e-03f, -1.01164368e-03f, 4.27930430e-03f,
        8.04328767e-04f, -1.56188442e-03f, 9.05212522e-01f, -8.03170842e-04f,
        -5.99331921e-04f, 2.34663580e-03f
    },
    {
        -4.13883543e+00f, -5.58400993e+01f, 3.43185921e+01f, 3.23713379e+01f,
        -4.29811096e+01f, -4.32164192e+00f, 1.28883581e+01f, -3.61994209e+01f,
        -2.03203476e+02f, -6.92278900e+01f, -3.28435059e+01f, 2.16205673e+01f,
        1.97530975e+01f, -2.28621753e+03f, -3.10765841e-04f, -2.60465196e-03f,
        1.88465812e-03f, 1.86067843e-03f, -2.71353708e-03f, -2.91033502e-04f,
        6.45107939e-04f, -2.06583319e-03f, -1.10450210e-02f, -3.93701997e-03f,
        -1.32755935e-03f, 9.33121366e-04f, 1.24970707e-03f, 8.78757715e-01f,
        1.05587067e-03f, -4.73657856e-03f
    }
};

/*
 * C: output matrix (design.json active.discrete_model.C), p x 2n, row-major;
 * y = C x + D u_prev in the sensors' units. Only the first 14 columns are stored: the rest are zero in every row.
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_C[FQ_PAPER_DUAL_F_NY][14u] = {
    {
        2.43280482e+00f, -2.84910035e+00f, 1.43000615e+00f, 2.15868041e-01f,
        2.40170574e+00f, -1.67696130e+00f, -1.85774672e+00f, -1.35272145e+00f,
        4.44011778e-01f, -2.15730786e-01f, -1.82494998e+00f, 8.33278149e-02f,
        -9.09654319e-01f, -1.80843306e+00f
    },
    {
        2.99811220e+00f, 3.11424994e+00f, -3.35399699e+00f, 1.57765198e+00f,
        2.65522361e+00f, -5.59780777e-01f, 1.92420852e+00f, 1.43097743e-01f,
        -2.03861332e+00f, 2.33709431e+00f, 1.27162663e-02f, 2.29222441e+00f,
        -3.10318422e+00f, -3.06878042e+00f
    }
};

/*
 * K: discrete LQR gain (design.json active.lqr.K), m x 2n, row-major; u = -K xh;
 * the update precomputes up = -K xp for the next output.
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_K[FQ_PAPER_DUAL_F_NU][FQ_PAPER_DUAL_F_NX] = {
    {
        9.93551758e+03f, 9.26841309e+03f, -2.36267505e+03f, -4.55383887e+03f,
        3.51119995e+03f, -2.21723804e+03f, -8.25697632e+01f, 1.73138745e+03f,
        2.32746582e+03f, 1.79036426e+03f, -1.10597302e+03f, 1.53491089e+03f,
        -8.64699463e+02f, 1.84819604e+03f, -4.72455531e-01f, -4.67937660e+00f,
        2.21853352e+00f, 2.78497362e+00f, -6.73109579e+00f, -2.70574999e+00f,
        -1.86684811e+00f, -1.16504705e+00f, -3.86037517e+00f, -5.36687002e-02f,
        3.41022110e+00f, 2.23659158e+00f, -4.99358594e-01f, -1.43479273e-01f
    },
    {
        9.21185840e+03f, 2.74267578e+03f, -2.21809668e+03f, 3.87821960e+02f,
        7.35303101e+02f, -8.38478088e+02f, -1.19699988e+03f, 2.22574780e+03f,
        -1.60121021e+03f, -1.83596960e+03f, 1.91236511e+03f, -2.60690723e+03f,
        -1.57657861e+03f, -4.75835037e+01f, -2.46781635e+01f, -2.33690548e+01f,
        6.85905695e+00f, 4.79533100e+00f, -6.24455023e+00f, 1.68312430e+00f,
        2.32317400e+00f, -4.28303146e+00f, -1.46208525e+00f, 1.27729881e+00f,
        -3.77518868e+00f, 1.68545902e+00f, 3.28380442e+00f, -4.50190353e+00f
    }
};

/*
 * MT: transpose of the Kalman current-estimator (filter) gain M (design.json
 * active.observer.M, 2n x p), p x 2n, row-major (row i is column i of M);
 * xh = xp + M (y - y_offset - C xp - D u_prev).
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_MT[FQ_PAPER_DUAL_F_NY][FQ_PAPER_DUAL_F_NX] = {
    {
        2.25142971e-01f, -1.45964295e-01f, 1.28106982e-01f, 1.20776474e-01f,
        1.80078447e-02f, 6.37457222e-02f, 3.33182476e-02f, 1.30227491e-01f,
        -9.11620166e-03f, 1.03283273e-02f, 6.84500411e-02f, 5.09450659e-02f,
        3.69672254e-02f, 3.17704342e-02f, 1.05431297e+02f, -3.57278839e+02f,
        5.05179346e-01f, -3.86800079e+01f, 3.51167694e+02f, -2.30711807e+02f,
        -2.15131470e+02f, -1.12834999e+02f, -8.81412125e+01f, -6.27272530e+01f,
        -1.24138786e+02f, 8.14526672e+01f, -7.64988251e+01f, -2.89887753e+01f
    },
    {
        1.42046899e-01f, 1.04121335e-01f, 6.04276592e-03f, 1.73564348e-02f,
        2.14388222e-02f, 2.96033882e-02f, 1.68717746e-02f, -1.67471431e-02f,
        -3.64034511e-02f, -4.13150229e-02f, -2.83973757e-02f, -6.68939552e-04f,
        1.45129813e-02f, 3.39726694e-02f, 1.87236938e+02f, 5.73986015e+01f,
        -1.08031868e+02f, 1.41431366e+02f, 6.23533554e+01f, 1.55933104e+01f,
        9.44780350e+01f, -5.75353670e+00f, -2.32496674e+02f, 1.07441704e+02f,
        -5.55616379e+01f, 1.42596375e+02f, -1.65277420e+02f, -5.02364426e+01f
    }
};

/*
 * KM: K M (the LQR gain times the estimator gain, computed in double from the stored
 * K and M), m x p, row-major; the output's command u = sat(up - KM r) = sat(-K xh).
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_KM[FQ_PAPER_DUAL_F_NU][FQ_PAPER_DUAL_F_NY] = {
    {
        6.56343628e+02f, 2.46074438e+03f
    },
    {
        5.08170068e+03f, -3.95514136e+03f
    }
};

/*
 * y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range);
 * a reading is valid when finite and within +-y_range.
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_y_range[FQ_PAPER_DUAL_F_NY] = {
    9.99999978e-03f, 9.99999978e-03f
};

/*
 * V_max: full-scale patch voltage, volts per unit command (design.json active.V_max), m.
 */
FQ_PAPER_DUAL_F_DATA_SECTION static const fq_paper_dual_f_real fq_paper_dual_f_V_max[FQ_PAPER_DUAL_F_NU] = {
    2.50000000e+02f, 2.50000000e+02f
};

/* u_max: command limit, |u| <= u_max (design.json active.u_max). */
static const fq_paper_dual_f_real fq_paper_dual_f_u_max = 1.00000000e+00f;

FQ_PAPER_DUAL_F_CODE_SECTION void fq_paper_dual_f_init(fq_paper_dual_f_state *s)
{
    fq_paper_dual_f_reset(s);
}

/* zero estimate and held command, so yp = C 0 + D 0 = 0 and up = -K 0 = 0 (the faults and counters are kept) */
static void fq_paper_dual_f_zero_estimate(fq_paper_dual_f_state *s)
{
    uint32_t j;
    for (j = 0u; j < (FQ_PAPER_DUAL_F_NX + FQ_PAPER_DUAL_F_NU); j++) {
        s->z[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_F_NX; j++) {
        s->xp[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_F_NU; j++) {
        s->u_prev[j] = 0.00000000e+00f;
        s->up[j] = 0.00000000e+00f;
    }
    for (j = 0u; j < FQ_PAPER_DUAL_F_NY; j++) {
        s->yp[j] = 0.00000000e+00f;
        s->r[j] = 0.00000000e+00f;
    }
}

FQ_PAPER_DUAL_F_CODE_SECTION void fq_paper_dual_f_reset(fq_paper_dual_f_state *s)
{
    uint32_t i;
    fq_paper_dual_f_zero_estimate(s);
    for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
        s->run[i] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

/* validity of the readings: .invalid, the run counters and the sensor fault bits */
static unsigned int fq_paper_dual_f_check_inputs(fq_paper_dual_f_state *s, const fq_paper_dual_f_inputs *in, fq_paper_dual_f_outputs *out)
{
    unsigned int invalid = 0u;
    unsigned int w = 0u;
    uint32_t i;
    for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
        if (fq_inrange_f(in->y[i], fq_paper_dual_f_y_range[i]) == 0u) {
            invalid |= (1u << i);
            if (s->run[i] < FQ_PAPER_DUAL_F_FAULT_AFTER) {
                s->run[i]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
        } else {
            s->run[i] = 0u;
        }
        if (s->run[i] >= FQ_PAPER_DUAL_F_FAULT_AFTER) {
            w |= (1u << i);
        }
    }
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
    return w;
}

FQ_PAPER_DUAL_F_RAMFUNC void fq_paper_dual_f_output(fq_paper_dual_f_state *s, const fq_paper_dual_f_inputs *in, fq_paper_dual_f_outputs *out)
{
    unsigned int w = fq_paper_dual_f_check_inputs(s, in, out);
    unsigned int finite = 1u;
    uint32_t i;
    fq_paper_dual_f_real *z = s->z;           /* [xh; u]: the command here, the corrected estimate in the update */

    if ((w == 0u) && (out->invalid == 0u)) {
        /* innovation: r = (y - y_offset) - yp, yp = C xp + D u_prev precomputed by the update */
        for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
            s->r[i] = in->y[i] - s->yp[i];
        }
    } else {
        /* the sample is dropped: r = 0, a prediction-only step */
        for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
            s->r[i] = 0.00000000e+00f;
        }
    }
    /* command: u = sat(up - KM r) = sat(-K (xp + M r)), up = -K xp precomputed by the update
       (r = 0: u = sat(up) exactly); a non-finite v fails both comparisons of fq_inrange */
    for (i = 0u; i < FQ_PAPER_DUAL_F_NU; i++) {
        const fq_paper_dual_f_real v = s->up[i] - fq_dot_f(fq_paper_dual_f_KM[i], s->r, FQ_PAPER_DUAL_F_NY);
        if (fq_isfinite_f(v) == 0u) {
            finite = 0u;
        } else if (fq_inrange_f(v, fq_paper_dual_f_u_max) == 0u) {
            w |= FQ_PAPER_DUAL_F_STATUS_CMD_SAT;
        } else {
            /* inside the limit */
        }
        z[FQ_PAPER_DUAL_F_NX + i] = fq_sat_f(v, fq_paper_dual_f_u_max);
    }
    if (finite == 0u) {
        w |= FQ_PAPER_DUAL_F_FAULT_NONFINITE;
    }
    if ((w & FQ_PAPER_DUAL_F_FAULT_HALT) != 0u) {
        /* fault: zero command, zero estimate (restarts from zero when the fault clears) */
        fq_paper_dual_f_zero_estimate(s);
    }
    for (i = 0u; i < FQ_PAPER_DUAL_F_NU; i++) {
        out->u[i] = z[FQ_PAPER_DUAL_F_NX + i];
        out->volts[i] = z[FQ_PAPER_DUAL_F_NX + i] * fq_paper_dual_f_V_max[i];
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_DUAL_F_FAULT_MASK));
    out->fault = s->fault;
}

FQ_PAPER_DUAL_F_RAMFUNC void fq_paper_dual_f_update(fq_paper_dual_f_state *s, const fq_paper_dual_f_inputs *in, fq_paper_dual_f_outputs *out)
{
    (void)in;
    if ((s->fault & FQ_PAPER_DUAL_F_FAULT_HALT) == 0u) {
        unsigned int finite = 1u;
        uint32_t i;
        uint32_t j;
        fq_paper_dual_f_real *z = s->z;       /* [xh; u] */
        /* correct: xh = xp + M r (M^T row by row; r = 0 for a dropped sample) */
        for (j = 0u; j < FQ_PAPER_DUAL_F_NX; j++) {
            z[j] = s->xp[j];
        }
        for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
            const fq_paper_dual_f_real ri = s->r[i];
            for (j = 0u; j < FQ_PAPER_DUAL_F_NX; j++) {
                z[j] += fq_paper_dual_f_MT[i][j] * ri;
            }
        }
        /* predict: xp = A xh + B u = [A B] [xh; u]; the command is held for D */
        for (j = 0u; j < FQ_PAPER_DUAL_F_NX; j++) {
            s->xp[j] = fq_dot_f(fq_paper_dual_f_AB[j], s->z, FQ_PAPER_DUAL_F_NX + FQ_PAPER_DUAL_F_NU);
            finite &= fq_isfinite_f(s->xp[j]);
        }
        for (j = 0u; j < FQ_PAPER_DUAL_F_NU; j++) {
            s->u_prev[j] = z[FQ_PAPER_DUAL_F_NX + j];
        }
        /* precompute for the next output: yp = C xp + D u (the command just held), up = -K xp */
        for (i = 0u; i < FQ_PAPER_DUAL_F_NY; i++) {
            s->yp[i] = fq_dot_f(fq_paper_dual_f_C[i], s->xp, 14u);
            finite &= fq_isfinite_f(s->yp[i]);
        }
        for (i = 0u; i < FQ_PAPER_DUAL_F_NU; i++) {
            s->up[i] = -fq_dot_f(fq_paper_dual_f_K[i], s->xp, FQ_PAPER_DUAL_F_NX);
            finite &= fq_isfinite_f(s->up[i]);
        }
        if (finite == 0u) {
            /* the command already went out; the next sample starts from a zero estimate */
            fq_paper_dual_f_zero_estimate(s);
            s->fault = (uint_least16_t)(s->fault | FQ_PAPER_DUAL_F_FAULT_NONFINITE);
            s->latched = (uint_least16_t)(s->latched | FQ_PAPER_DUAL_F_FAULT_NONFINITE);
            out->fault = s->fault;
        }
    }
}

FQ_PAPER_DUAL_F_RAMFUNC void fq_paper_dual_f_step(fq_paper_dual_f_state *s, const fq_paper_dual_f_inputs *in, fq_paper_dual_f_outputs *out)
{
    fq_paper_dual_f_output(s, in, out);
    fq_paper_dual_f_update(s, in, out);
}
