"""colcon (ament_python) build script of robot_3r_planners; pip users install the root pyproject instead."""

from setuptools import find_packages, setup

PACKAGE = 'robot_3r_planners'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    # Benchmark problem files and the CS460 world's maps ship inside the Python package (found there).
    package_data={'robot_3r_planners': ['bench/problems/*.yaml', 'planar/maps/*.txt']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='robot_3r maintainers',
    maintainer_email='maintainers@robot3r.dev',
    description='Planning core (RRT, RRT*, Informed RRT*, PRM, A*), the arm planning problem on the 3R collision checker, the planner nodes and the benchmark.',
    license='MIT',
    extras_require={'test': ['pytest']},
    # Every executable starts behind the start-up guard (robot_3r_description/startup.py).
    entry_points={
        'console_scripts': [
            'sampling_based_planner = robot_3r_description.startup:node.robot_3r_planners.nodes.sampling_based_planner',
            'informed_rrts_planner = robot_3r_description.startup:node.robot_3r_planners.nodes.informed_rrts_planner',
            'robot_3r_param = robot_3r_description.startup:tool.robot_3r_planners.tools.param',
            'robot_3r_bench = robot_3r_description.startup:tool.robot_3r_planners.bench.cli',
        ],
    },
)
