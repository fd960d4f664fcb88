set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/quarter-circle/altitude.png'
set title 'Quarter circle: altitude'
set xlabel 'time [s]'
set ylabel 'z_W [m]'
plot 'docs/results/quarter-circle/track_v1.dat' u 1:4 w l lw 2 t '1 m/s', 'docs/results/quarter-circle/track_v9.dat' u 1:4 w l lw 2 t '9 m/s'
