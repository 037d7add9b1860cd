build/app/vcnav-cli bench phantom:pipe --size 512x512 --threads 1 --modes prc,dfb,leap,oracle,vtk --repeat 1 --frames 0:8 --json out/bt/pipe-512x512-t1.json
