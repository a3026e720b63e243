# A simulated record with its truth columns, then the self-calibrating estimator from first guesses:
accelid simulate --scenario hard --seed 7 -o hard.csv
accelid estimate --method adaptive --omega0 0.09 --xi 0.0025 hard.csv -o est.csv
# The paper's Kalman filter told w0 and xi, with the summary of the statuses on stderr:
accelid estimate --method kalman --omega0 0.1 --xi 0.005 --summary hard.csv -o kalman.csv
# A figure of the signal and the estimate:
accelid plot --input hard.csv est.csv -o est.png
# Monte Carlo against the Cramer-Rao bound, and the least-squares window's own numbers:
accelid evaluate --scenario hard --runs 10 --methods kalman,lsq,adaptive
accelid coefficients --omega0 0.1 --xi 0.005 --window 1257 --table summary
# A raw float64 stream from a pipe, estimated as it arrives:
accelid simulate --seed 1 -o - | accelid estimate --method kalman --omega0 0.1 --xi 0.005 - > live.csv
