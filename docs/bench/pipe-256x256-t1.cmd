build/app/vcnav-cli bench phantom:pipe --size 256x256 --threads 1 --modes prc,dfb,leap,oracle,vtk --repeat 1 --frames 0:16 --json out/bt/pipe-256x256-t1.json
