from setuptools import setup

package_name = 'shark_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Shark digital twin team',
    maintainer_email='dev@shark.example',
    description='rosbag2 MCAP recording and repair',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder_node = shark_bag.recorder:main',
            'repair = shark_bag.repair:main',
            'analyze = shark_bag.analyze:main',
            'play = shark_bag.play:main',
            'sweep = shark_bag.sweep:main',
            'identify = shark_bag.identify:main',
        ],
    },
)
