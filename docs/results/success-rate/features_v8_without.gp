set terminal pngcairo size 1000,760 font 'Sans,11'
set grid
set output 'docs/results/success-rate/features_v8_without.png'
set title 'Feature in the image, 8 m/s, without perception objective (20/20 succeeded)'
set xlabel 's_x [-]'
set ylabel 's_y [-] (down)'
set xrange [-1.25:1.25]
set yrange [0.95:-0.95]
set cblabel 'distance [m]'
set palette rgb 33,13,10
set object 1 rect from -1.19,-0.89 to 1.19,0.89 fs empty border lc rgb 'black'
set object 2 rect from -0.9,-0.65 to 0.9,0.65 fs empty border lc rgb 'red' dt 2
plot 'docs/results/success-rate/features_v8_without.dat' u 1:2:3 w p pt 7 ps 0.3 lc palette notitle
