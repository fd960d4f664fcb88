set terminal pngcairo size 1400,640 font 'Sans,11'
set grid
set output 'docs/results/visual-prediction/prediction_image.png'
set multiplot layout 1,2 title 'Predicted vs actual feature tracks over 1 s horizons (9 m/s), rotation-compensated image'
set xlabel 's_x in the virtual camera [-]'
set ylabel 's_y in the virtual camera [-] (down)'
set yrange [*:*] reverse
set key outside bottom center horizontal
set title '(a) model twist, exact depth'
plot 'docs/results/visual-prediction/actual_track_virtual.dat' u 2:3 w l lc rgb 'gray70' t 'whole flight', 'docs/results/visual-prediction/prediction_tracks_model_n0.dat' u 4:5 w l lw 3 lc rgb 'black' t 'actual', '' u 6:7 w l lw 3 lc rgb 'red' t 'bearing vector', '' u 8:9 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous (dashed, on top)', '' u 4:5 every ::0::0 w p pt 7 ps 1.5 lc rgb 'black' t 'start'
set title '(b) true twist, depth/distance ±10 %'
plot 'docs/results/visual-prediction/actual_track_virtual.dat' u 2:3 w l lc rgb 'gray70' t 'whole flight', 'docs/results/visual-prediction/prediction_tracks_truth_n10.dat' u 4:5 w l lw 3 lc rgb 'black' t 'actual', '' u 6:7 w l lw 3 lc rgb 'red' t 'bearing vector', '' u 8:9 w l lw 2 dt 2 lc rgb 'dark-green' t 'homogeneous (dashed, on top)', '' u 4:5 every ::0::0 w p pt 7 ps 1.5 lc rgb 'black' t 'start'
unset multiplot
