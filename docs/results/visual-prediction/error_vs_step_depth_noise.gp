set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/visual-prediction/error_vs_step_depth_noise.png'
set title 'Prediction error with a depth / distance error at the start (true twist)'
set xlabel 'horizon step k (dt = 0.05 s)'
set ylabel 'mean |s_{pred} - s_{true}| [-] (normalised image units)'
set logscale y
set format y '10^{%L}'
set key left top
plot 'docs/results/visual-prediction/err_truth_bearing_n0.dat' u 1:3 w l lw 2 lc rgb 'red' t 'bearing, exact d', 'docs/results/visual-prediction/err_truth_homogeneous_n0.dat' u 1:3 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous, exact Z', 'docs/results/visual-prediction/err_truth_bearing_n5.dat' u 1:3 w lp lw 2 pt 7 lc rgb 'red' t 'bearing, d ±5 %', 'docs/results/visual-prediction/err_truth_homogeneous_n5.dat' u 1:3 w lp lw 2 pt 5 dt 2 lc rgb 'dark-green' t 'homogeneous, Z ±5 %', 'docs/results/visual-prediction/err_truth_bearing_n10.dat' u 1:3 w lp lw 2 pt 9 lc rgb 'dark-red' t 'bearing, d ±10 %', 'docs/results/visual-prediction/err_truth_homogeneous_n10.dat' u 1:3 w lp lw 2 pt 11 dt 2 lc rgb 'forest-green' t 'homogeneous, Z ±10 %'
