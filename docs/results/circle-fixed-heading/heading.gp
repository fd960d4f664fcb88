set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/circle-fixed-heading/heading.png'
set title 'Circle with heading reference 0: heading the controller chose'
set xlabel 'time [s]'
set ylabel 'heading [deg]'
plot 'docs/results/circle-fixed-heading/track.dat' u 1:8 w l lw 2 t 'flown heading', 0 dt 2 t 'reference'
