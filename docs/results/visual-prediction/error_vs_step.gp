set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/visual-prediction/error_vs_step.png'
set title 'Prediction error over the horizon (9 m/s quarter circle, exact depth)'
set xlabel 'horizon step k (dt = 0.05 s)'
set ylabel 'mean |s_{pred} - s_{true}| [-] (normalised image units)'
set logscale y
set format y '10^{%L}'
set key left top
plot 'docs/results/visual-prediction/err_truth_bearing_n0.dat' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing vector, true twist', 'docs/results/visual-prediction/err_truth_homogeneous_n0.dat' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, true twist', 'docs/results/visual-prediction/err_model_bearing_n0.dat' u 1:3 w lp lw 2 pt 6 lc rgb 'orange-red' t 'bearing vector, model twist', 'docs/results/visual-prediction/err_model_homogeneous_n0.dat' u 1:3 w lp lw 2 pt 4 dt 2 lc rgb 'forest-green' t 'homogeneous, model twist'
