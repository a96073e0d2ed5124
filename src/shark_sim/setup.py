from glob import glob

from setuptools import setup

package_name = 'shark_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name, f'{package_name}.model'],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
        (f'share/{package_name}/config', glob('config/*.yaml') + glob('config/*.xml')),
        (f'share/{package_name}/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Shark digital twin team',
    maintainer_email='dev@shark.example',
    description='Robotic shark simulator: dynamics core, batch runs, reproduction',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'reproduce = shark_sim.reproduce:main',
            'calibrate = shark_sim.calibrate:main',
            'turning = shark_sim.turning:main',
            'sim_node = shark_sim.sim_node:main',
            'robot = shark_sim.robot:main',
            'mission_node = shark_sim.mission:main',
            'survey_node = shark_sim.survey_node:main',
            'launch = shark_sim.launcher:main',
        ],
    },
)
